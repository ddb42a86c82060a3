//! A load generator: N client processes, each streaming a UR5 circle to its own session at a
//! fixed rate, pacing with absolute-deadline sleeps as a control loop does.
//!
//! `cargo run --release -p rangedik-client --example load -- --clients N --rate HZ --seconds S
//! [--prefix P] [--wait spin|hybrid|block]`
//!
//! Prints, per client and pooled: round trip p50/p99/p99.9/max; deadline misses (a round trip
//! longer than the period, the tick's budget); lost answers (none within 100 ms, or an error);
//! late ones (the daemon's own over-budget flag); skipped ticks (the client's own sleep woke it
//! a whole period late, so it went on with the current tick: the machine's scheduling, not the
//! daemon's answers); and the daemon's CPU use over the run from `/proc/PID/stat` (PID:
//! `--daemon-pid`, else the `rangedik` process running `serve` with this prefix). The last line
//! is one JSON object: `clients`, `rate_hz`, `seconds`, `p50_us`, `p99_us`, `p999_us`, `max_us`,
//! `deadline_misses`, `lost`, `late`, `skipped`, `daemon_cpu_percent`, `wait` (and with
//! `--soak`: `rss_growth_kib`, `threads_growth`, `fds_growth`, `shm_growth`).

mod common;

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use clap::Parser;
use rangedik_client::protocol::WaitStrategy;
use rangedik_client::Client;

#[derive(Parser, Debug, Clone)]
#[command(about = "N client processes streaming to the rangedik daemon; prints latency figures")]
struct Args {
    /// Client processes, one session each.
    #[arg(long, default_value_t = 1)]
    clients: usize,
    /// Goal updates per second per client.
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Length of the measured run (s).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// The daemon's service prefix.
    #[arg(long, default_value = "rangedik")]
    prefix: String,
    /// How each client waits for its answers: spin, hybrid or block.
    #[arg(long, default_value = "hybrid", value_parser = parse_wait)]
    wait: WaitStrategy,
    /// Busy-polling of a hybrid wait before it sleeps (µs).
    #[arg(long, default_value_t = rangedik_client::DEFAULT_SPIN.as_secs_f64() * 1e6)]
    spin_us: f64,
    /// The robot to open sessions on (its first chain follows the UR5 circle's shape).
    #[arg(long, default_value = "ur5")]
    robot: String,
    /// The daemon's process id (default: found in /proc).
    #[arg(long)]
    daemon_pid: Option<u32>,
    /// Soak mode: sample the daemon's RSS, threads, file descriptors and /dev/shm files every
    /// second, and report their growth from the end of the warm-up (the first minute, or the
    /// first third of a shorter run) to the end; exit with an error if any answer was lost, the
    /// RSS grew by 1 MiB or more, or a count grew.
    #[arg(long)]
    soak: bool,
    /// Spread the clients' tick phases evenly over the period (client k ticks k/N of a period
    /// after client 0), as independent control loops are, instead of all ticking at once (the
    /// default: every client wakes at the same instant, the worst case for one worker).
    #[arg(long)]
    spread: bool,
    /// Internal: run as client number K (spawned by the parent).
    #[arg(long, hide = true)]
    child: Option<usize>,
}

fn parse_wait(s: &str) -> Result<WaitStrategy, String> {
    match s {
        "spin" => Ok(WaitStrategy::Spin),
        "hybrid" => Ok(WaitStrategy::Hybrid),
        "block" => Ok(WaitStrategy::Block),
        _ => Err(format!("{s:?}: expected spin, hybrid or block")),
    }
}

/// What one client measured.
#[derive(Default)]
struct ClientResult {
    round_trips_ns: Vec<u64>,
    /// The daemon's own receive-to-send time of each answer (`Answer::solve_time_ns`).
    daemon_ns: Vec<u64>,
    misses: u64,
    lost: u64,
    late: u64,
    skipped: u64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    if args.child.is_some() {
        return run_child(&args);
    }
    run_parent(&args)
}

/// One client: open a session, say `ready`, wait for `go`, stream, print the results.
fn run_child(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let mut client = Client::connect(&args.prefix)?;
    client.set_wait(args.wait, Duration::from_secs_f64(args.spin_us * 1e-6));
    let mut session = client.open_session(&args.robot, None)?;
    println!("ready");
    std::io::stdout().flush()?;
    let mut line = String::new();
    std::io::stdin().read_line(&mut line)?;
    let period = Duration::from_secs_f64(1.0 / args.rate);
    let ticks = (args.seconds * args.rate).round() as u64;
    let mut result = ClientResult {
        round_trips_ns: Vec::with_capacity(ticks as usize),
        daemon_ns: Vec::with_capacity(ticks as usize),
        ..Default::default()
    };
    let phase = match args.child {
        Some(k) if args.spread => period.mul_f64(k as f64 / args.clients.max(1) as f64),
        _ => Duration::ZERO,
    };
    let start = Instant::now() + period + phase;
    let mut k = 0u64;
    while k < ticks {
        let tick = start + period.mul_f64(k as f64);
        sleep_until(tick);
        let now = Instant::now();
        // A whole period behind: skip to the current tick, counting the skipped ones.
        let behind = ((now - tick).as_secs_f64() / period.as_secs_f64()) as u64;
        if behind >= 1 {
            let skipped = behind.min(ticks - k);
            result.skipped += skipped;
            k += skipped;
            continue;
        }
        let theta = 2.0 * std::f64::consts::PI * (k as f64 / args.rate) / 4.0;
        let goal = common::ur5_circle_goal(&session, theta);
        let sent = Instant::now();
        let answer = session
            .send(&goal)
            .and_then(|_| session.wait(Duration::from_millis(100)));
        let answered = Instant::now();
        match answer {
            Ok(a) => {
                result
                    .round_trips_ns
                    .push((answered - sent).as_nanos() as u64);
                result.daemon_ns.push(a.solve_time_ns);
                result.misses += u64::from(answered - sent > period);
                result.late += u64::from(a.deadline_missed == 1);
            }
            Err(_) => {
                result.lost += 1;
                result.misses += 1;
            }
        }
        k += 1;
    }
    let mut out = std::io::stdout().lock();
    write!(
        out,
        "result {} {} {} {} {}",
        ticks, result.misses, result.lost, result.late, result.skipped
    )?;
    for (rt, d) in result.round_trips_ns.iter().zip(&result.daemon_ns) {
        write!(out, " {rt}:{d}")?;
    }
    writeln!(out)?;
    out.flush()?;
    drop(out);
    session.close()?;
    Ok(())
}

/// Sleeps until `deadline` on the monotonic clock (an absolute deadline: a late wake-up does not
/// shift the next one).
fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline > now {
        std::thread::sleep(deadline - now);
    }
}

/// The parent: spawn the clients, start them together, collect and print.
fn run_parent(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    // Fail early, with the SDK's message, if no daemon serves the prefix.
    drop(Client::connect(&args.prefix)?);
    let exe = std::env::current_exe()?;
    let wait = format!("{:?}", args.wait).to_lowercase();
    let mut children: Vec<Child> = Vec::with_capacity(args.clients);
    for k in 0..args.clients {
        let child = Command::new(&exe)
            .args(["--child", &k.to_string(), "--prefix", &args.prefix])
            .args(["--rate", &args.rate.to_string(), "--seconds"])
            .args([
                &args.seconds.to_string(),
                "--wait",
                &wait,
                "--robot",
                &args.robot,
            ])
            .args(["--spin-us", &args.spin_us.to_string()])
            .args(["--clients", &args.clients.to_string()])
            .args(args.spread.then_some("--spread"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()?;
        children.push(child);
    }
    let mut readers: Vec<_> = children
        .iter_mut()
        .map(|c| BufReader::new(c.stdout.take().expect("piped")))
        .collect();
    for (k, reader) in readers.iter_mut().enumerate() {
        let mut line = String::new();
        reader.read_line(&mut line)?;
        if line.trim() != "ready" {
            return Err(format!("client {k} did not start: {line:?}").into());
        }
    }
    let pid = args.daemon_pid.or_else(|| find_daemon(&args.prefix));
    let cpu_before = pid.and_then(cpu_ticks);
    let started = Instant::now();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let sampler = (args.soak && pid.is_some()).then(|| {
        let (pid, stop) = (pid.unwrap_or(0), stop.clone());
        let run = Duration::from_secs_f64(args.seconds);
        std::thread::spawn(move || {
            let mut samples = Vec::new();
            // Until the run's end: after it the clients close their sessions, and the daemon
            // gives back what they held.
            while !stop.load(std::sync::atomic::Ordering::Relaxed) && started.elapsed() < run {
                if let Some(s) = Footprint::of(pid) {
                    samples.push((started.elapsed().as_secs_f64(), s));
                }
                std::thread::sleep(Duration::from_secs(1));
            }
            samples
        })
    });
    for child in &mut children {
        let stdin = child.stdin.as_mut().expect("piped");
        writeln!(stdin, "go")?;
        stdin.flush()?;
    }
    let mut results = Vec::with_capacity(args.clients);
    for (k, reader) in readers.iter_mut().enumerate() {
        let mut line = String::new();
        reader.read_line(&mut line)?;
        results.push(parse_result(&line).ok_or_else(|| format!("client {k}: {line:?}"))?);
    }
    let wall = started.elapsed().as_secs_f64();
    let cpu_after = pid.and_then(cpu_ticks);
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let samples = sampler.map(|s| s.join().unwrap_or_default());
    for mut child in children {
        child.wait()?;
    }
    let daemon_cpu = match (cpu_before, cpu_after) {
        (Some(a), Some(b)) => Some(100.0 * (b - a) as f64 / clock_ticks_per_second() / wall),
        _ => None,
    };

    println!(
        "{} clients × {} Hz × {} s, client wait {wait}:",
        args.clients, args.rate, args.seconds
    );
    let mut pooled = ClientResult::default();
    for (k, r) in results.iter_mut().enumerate() {
        println!("  client {k:2}: {}", summary(r));
        pooled.round_trips_ns.extend_from_slice(&r.round_trips_ns);
        pooled.daemon_ns.extend_from_slice(&r.daemon_ns);
        pooled.misses += r.misses;
        pooled.lost += r.lost;
        pooled.late += r.late;
        pooled.skipped += r.skipped;
    }
    println!("  pooled   : {}", summary(&mut pooled));
    match daemon_cpu {
        Some(c) => println!(
            "  daemon CPU: {c:.1} % of one core (pid {})",
            pid.unwrap_or(0)
        ),
        None => println!("  daemon CPU: unknown (no daemon process found; pass --daemon-pid)"),
    }
    let soak = samples.as_deref().map(|s| soak_growth(s, args.seconds));
    if let Some(Some((warm, growth))) = &soak {
        println!(
            "  soak, after the first {warm:.0} s: RSS {:+} KiB, threads {:+}, fds {:+}, /dev/shm files {:+}",
            growth.rss_kib, growth.threads, growth.fds, growth.shm
        );
    }
    let mut d = std::mem::take(&mut pooled.daemon_ns);
    d.sort_unstable();
    let daemon_us = |p: f64| percentile(&d, p) as f64 * 1e-3;
    let v = &mut pooled.round_trips_ns;
    v.sort_unstable();
    let us = |p: f64| percentile(v, p) as f64 * 1e-3;
    let soak_json = match &soak {
        Some(Some((_, g))) => format!(
            ", \"rss_growth_kib\": {}, \"threads_growth\": {}, \"fds_growth\": {}, \"shm_growth\": {}",
            g.rss_kib, g.threads, g.fds, g.shm
        ),
        _ => String::new(),
    };
    println!(
        "{{\"clients\": {}, \"rate_hz\": {}, \"seconds\": {}, \"p50_us\": {:.1}, \"p99_us\": {:.1}, \"p999_us\": {:.1}, \"max_us\": {:.1}, \"deadline_misses\": {}, \"lost\": {}, \"late\": {}, \"skipped\": {}, \"daemon_cpu_percent\": {}, \"wait\": \"{wait}\", \"daemon_p50_us\": {:.1}, \"daemon_p99_us\": {:.1}{soak_json}}}",
        args.clients,
        args.rate,
        args.seconds,
        us(0.5),
        us(0.99),
        us(0.999),
        us(1.0),
        pooled.misses,
        pooled.lost,
        pooled.late,
        pooled.skipped,
        daemon_cpu.map_or("null".to_owned(), |c| format!("{c:.1}")),
        daemon_us(0.5),
        daemon_us(0.99),
    );
    if args.soak {
        let Some(Some((_, g))) = soak else {
            return Err("soak: no daemon process to sample (pass --daemon-pid)".into());
        };
        if pooled.lost > 0 || g.rss_kib >= 1024 || g.threads > 0 || g.fds > 0 || g.shm > 0 {
            return Err(format!("soak failed: {} lost, growth {g:?}", pooled.lost).into());
        }
    }
    Ok(())
}

/// What the daemon holds: resident memory, threads, file descriptors, files in /dev/shm.
#[derive(Clone, Copy, Debug, Default)]
struct Footprint {
    rss_kib: i64,
    threads: i64,
    fds: i64,
    shm: i64,
}

impl Footprint {
    fn of(pid: u32) -> Option<Self> {
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
        let field = |name: &str| -> Option<i64> {
            let line = status.lines().find(|l| l.starts_with(name))?;
            line.split_whitespace().nth(1)?.parse().ok()
        };
        let count = |dir: String| std::fs::read_dir(dir).map_or(0, |d| d.count() as i64);
        Some(Self {
            rss_kib: field("VmRSS:")?,
            threads: field("Threads:")?,
            fds: count(format!("/proc/{pid}/fd")),
            shm: count("/dev/shm".into()),
        })
    }
}

/// The warm-up (the first minute, or the first third of a shorter run) and the growth after it:
/// for the RSS the largest rise over its value at the end of the warm-up; for the counts the
/// rise of the smallest of the last five samples (a descriptor the daemon holds for a moment —
/// its periodic dead-node cleanup opens some — is not growth; one it keeps is).
fn soak_growth(samples: &[(f64, Footprint)], seconds: f64) -> Option<(f64, Footprint)> {
    let warm = 60.0_f64.min(seconds / 3.0);
    let after: Vec<Footprint> = samples
        .iter()
        .filter(|(t, _)| *t >= warm)
        .map(|(_, s)| *s)
        .collect();
    let base = *after.first()?;
    let tail = &after[after.len().saturating_sub(5)..];
    let settled = |f: fn(&Footprint) -> i64| tail.iter().map(f).min().unwrap_or(0);
    let growth = Footprint {
        rss_kib: after
            .iter()
            .map(|s| s.rss_kib - base.rss_kib)
            .max()
            .unwrap_or(0),
        threads: settled(|s| s.threads) - base.threads,
        fds: settled(|s| s.fds) - base.fds,
        shm: settled(|s| s.shm) - base.shm,
    };
    Some((warm, growth))
}

fn summary(r: &mut ClientResult) -> String {
    let mut d = r.daemon_ns.clone();
    d.sort_unstable();
    let v = &mut r.round_trips_ns;
    v.sort_unstable();
    let us = |p: f64| percentile(v, p) as f64 * 1e-3;
    format!(
        "{} answers, round trip p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs \
         (in the daemon p50 {:.1} µs, p99 {:.1} µs); \
         {} deadline misses, {} lost, {} late, {} ticks skipped",
        v.len(),
        us(0.5),
        us(0.99),
        us(0.999),
        us(1.0),
        percentile(&d, 0.5) as f64 * 1e-3,
        percentile(&d, 0.99) as f64 * 1e-3,
        r.misses,
        r.lost,
        r.late,
        r.skipped
    )
}

/// Nearest rank on (len − 1) · p of sorted `v` (0 when empty).
fn percentile(v: &[u64], p: f64) -> u64 {
    if v.is_empty() {
        return 0;
    }
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn parse_result(line: &str) -> Option<ClientResult> {
    let mut words = line.split_whitespace();
    if words.next()? != "result" {
        return None;
    }
    let mut number = || words.next()?.parse::<u64>().ok();
    let (_ticks, misses, lost, late) = (number()?, number()?, number()?, number()?);
    let skipped = number()?;
    let mut round_trips_ns = Vec::new();
    let mut daemon_ns = Vec::new();
    for pair in line.split_whitespace().skip(6) {
        let (rt, d) = pair.split_once(':')?;
        round_trips_ns.push(rt.parse().ok()?);
        daemon_ns.push(d.parse().ok()?);
    }
    Some(ClientResult {
        round_trips_ns,
        daemon_ns,
        misses,
        lost,
        late,
        skipped,
    })
}

/// The `rangedik` process serving `prefix`: `serve` on its command line and either the prefix
/// or no `--prefix` (the default prefix) there.
fn find_daemon(prefix: &str) -> Option<u32> {
    let mut found = None;
    for entry in std::fs::read_dir("/proc").ok()? {
        let Ok(entry) = entry else { continue };
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let comm = std::fs::read_to_string(entry.path().join("comm")).unwrap_or_default();
        if comm.trim() != "rangedik" {
            continue;
        }
        let cmdline = std::fs::read(entry.path().join("cmdline")).unwrap_or_default();
        let words: Vec<String> = cmdline
            .split(|&b| b == 0)
            .map(|w| String::from_utf8_lossy(w).into_owned())
            .collect();
        if !words.iter().any(|w| w == "serve") {
            continue;
        }
        let given = words
            .iter()
            .position(|w| w == "--prefix")
            .and_then(|i| words.get(i + 1));
        if given.map_or(prefix == "rangedik", |p| p == prefix) {
            found = Some(pid);
        }
    }
    found
}

/// utime + stime of a process, in clock ticks (`/proc/PID/stat` fields 14 and 15).
fn cpu_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name is in parentheses and may contain spaces: count from the last ')'.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: u64 = fields.get(11)?.parse().ok()?;
    let stime: u64 = fields.get(12)?.parse().ok()?;
    Some(utime + stime)
}

/// `sysconf(_SC_CLK_TCK)`; 100 on every Linux this runs on (the examples depend on the SDK
/// alone, without libc).
fn clock_ticks_per_second() -> f64 {
    100.0
}
