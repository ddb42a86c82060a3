//! CPUs: which are online, and pinning a thread to some of them (Linux).

/// The online CPUs (Linux: `/sys/devices/system/cpu/online`, e.g. `0-3,6`); `None` where
/// unknown. A worker may be pinned to any of them, also outside the daemon's own affinity.
pub fn online_cpus() -> Option<Vec<usize>> {
    parse_cpu_list(&std::fs::read_to_string("/sys/devices/system/cpu/online").ok()?)
}

/// A Linux CPU list (`0-3,6`, as in `/sys/devices/system/cpu/online` and
/// `Cpus_allowed_list`); `None` if it does not parse.
pub fn parse_cpu_list(list: &str) -> Option<Vec<usize>> {
    let mut cpus = Vec::new();
    for part in list.trim().split(',') {
        match part.split_once('-') {
            Some((a, b)) => cpus.extend(a.parse::<usize>().ok()?..=b.parse::<usize>().ok()?),
            None => cpus.push(part.parse().ok()?),
        }
    }
    Some(cpus)
}

/// Pins the calling thread to `cpus` (sched_setaffinity(2)).
#[cfg(target_os = "linux")]
pub fn pin_current_thread(cpus: &[usize]) -> std::io::Result<()> {
    // SAFETY: an all-zero cpu_set_t is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let capacity = 8 * std::mem::size_of::<libc::cpu_set_t>();
    for &cpu in cpus {
        if cpu >= capacity {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("CPU {cpu} is beyond the {capacity} a CPU set holds"),
            ));
        }
        // SAFETY: `cpu` is below the set's capacity (checked above).
        unsafe { libc::CPU_SET(cpu, &mut set) };
    }
    // SAFETY: `set` is a valid cpu_set_t that outlives the call; pid 0 is this thread.
    let rc = unsafe { libc::sched_setaffinity(0, std::mem::size_of_val(&set), &set) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Locks the process's memory, present and future (mlockall(2)).
#[cfg(target_os = "linux")]
pub fn lock_memory() -> std::io::Result<()> {
    // SAFETY: mlockall takes flags only.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Locks the process's memory: unsupported off Linux.
#[cfg(not(target_os = "linux"))]
pub fn lock_memory() -> std::io::Result<()> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "mlockall is Linux-only here",
    ))
}

/// Pins the calling thread to `cpus`: unsupported off Linux.
#[cfg(not(target_os = "linux"))]
pub fn pin_current_thread(_cpus: &[usize]) -> std::io::Result<()> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "CPU pinning is only supported on Linux",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_lists_parse() {
        assert_eq!(parse_cpu_list("0-3,6\n"), Some(vec![0, 1, 2, 3, 6]));
        assert_eq!(parse_cpu_list("1"), Some(vec![1]));
        assert_eq!(parse_cpu_list("a-b"), None);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_thread_pins_to_an_online_cpu_and_refuses_an_impossible_one() {
        let cpu = online_cpus().and_then(|c| c.first().copied()).unwrap_or(0);
        std::thread::spawn(move || {
            pin_current_thread(&[cpu]).unwrap();
            let status = std::fs::read_to_string("/proc/thread-self/status").unwrap();
            let allowed = status
                .lines()
                .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
                .unwrap();
            assert_eq!(parse_cpu_list(allowed), Some(vec![cpu]));
            assert!(pin_current_thread(&[1 << 20]).is_err());
        })
        .join()
        .unwrap();
    }
}
