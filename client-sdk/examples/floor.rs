//! The machine's floor under `load`: the same pacing and the same figures, with no daemon, no
//! iceoryx2 and no solver. N client threads each pace a request at `--rate` with
//! absolute-deadline sleeps, hand it to one server thread through an atomic in shared memory,
//! and wait for the answer as the SDK's hybrid wait does: busy-polling for `--spin-us`, then
//! parked until the server unparks it; the server polls every slot (yielding between passes, as
//! a pool worker does) and busy-works `--work-us` per request, standing in for one solve. Whatever this measures — the OS's wake-ups, the hypervisor taking a vCPU away, one
//! server serving N requests that arrive together — no daemon on this machine can beat.
//!
//! `cargo run --release -p rangedik-client --example floor -- --clients N --rate HZ --seconds S
//! [--work-us W] [--spread]`
//!
//! With `--hiccups` it measures only how the machine runs one thread: the calling thread reads
//! the clock in a loop for `--seconds` and counts the jumps (the thread was not run), by length
//! (run it under `taskset -c K`, and `chrt -f 50` to see what no other thread of the guest
//! causes).
//!
//! Its last line is one JSON object with `load`'s keys (`clients`, `rate_hz`, `seconds`,
//! `p50_us`, `p99_us`, `p999_us`, `max_us`, `deadline_misses`, `skipped`), plus `work_us` and
//! `stalls_over_500us` / `stalls_over_1ms`: how often the server's own polling loop saw the
//! clock jump by that much between two passes (its thread was not run).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::Parser;

#[derive(Parser, Debug)]
#[command(about = "The machine's latency floor for `load`: paced clients, one polling server")]
struct Args {
    /// Client threads.
    #[arg(long, default_value_t = 1)]
    clients: usize,
    /// Requests per second per client.
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Length of the run (s).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// The server's busy work per request (µs): the daemon's own time per answer.
    #[arg(long, default_value_t = 10.0)]
    work_us: f64,
    /// Spread the clients' phases evenly over the period (as `load --spread`).
    #[arg(long)]
    spread: bool,
    /// A client's busy-polling for its answer before it parks (µs).
    #[arg(long, default_value_t = rangedik_client::DEFAULT_SPIN.as_secs_f64() * 1e6)]
    spin_us: f64,
    /// Only count the calling thread's stalls (clock jumps) over the run, by length.
    #[arg(long)]
    hiccups: bool,
}

/// One client's mailbox: the sequence it asks for, the sequence the server answered, whether
/// the client sleeps for it, and the client's thread to unpark.
#[derive(Default)]
struct Slot {
    request: AtomicU64,
    answer: AtomicU64,
    sleeping: AtomicBool,
    client: std::sync::OnceLock<std::thread::Thread>,
}

fn main() {
    let args = Args::parse();
    if args.hiccups {
        hiccups(Duration::from_secs_f64(args.seconds));
        return;
    }
    let slots: Arc<Vec<Slot>> = Arc::new((0..args.clients).map(|_| Slot::default()).collect());
    let stop = Arc::new(AtomicBool::new(false));
    let work = Duration::from_secs_f64(args.work_us * 1e-6);
    let server = {
        let (slots, stop) = (slots.clone(), stop.clone());
        std::thread::spawn(move || serve(&slots, &stop, work))
    };
    let period = Duration::from_secs_f64(1.0 / args.rate);
    let ticks = (args.seconds * args.rate).round() as u64;
    let start = Instant::now() + period;
    let clients: Vec<_> = (0..args.clients)
        .map(|k| {
            let slots = slots.clone();
            let phase = if args.spread {
                period.mul_f64(k as f64 / args.clients as f64)
            } else {
                Duration::ZERO
            };
            let spin = Duration::from_secs_f64(args.spin_us * 1e-6);
            std::thread::spawn(move || client(&slots[k], start + phase, period, ticks, spin))
        })
        .collect();
    let mut round_trips: Vec<u64> = Vec::new();
    let (mut misses, mut skipped) = (0u64, 0u64);
    for c in clients {
        let (rt, s) = c.join().expect("client thread");
        misses += rt
            .iter()
            .filter(|&&ns| ns > period.as_nanos() as u64)
            .count() as u64;
        skipped += s;
        round_trips.extend(rt);
    }
    stop.store(true, Ordering::Relaxed);
    let (over_500us, over_1ms) = server.join().expect("server thread");
    round_trips.sort_unstable();
    let us = |p: f64| {
        if round_trips.is_empty() {
            return 0.0;
        }
        round_trips[((round_trips.len() - 1) as f64 * p).round() as usize] as f64 * 1e-3
    };
    println!(
        "{} clients × {} Hz × {} s, {} µs of work per request: {} answers, round trip p50 {:.1} µs, \
         p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; {misses} deadline misses, {skipped} ticks \
         skipped; server stalls over 500 µs: {over_500us}, over 1 ms: {over_1ms}",
        args.clients,
        args.rate,
        args.seconds,
        args.work_us,
        round_trips.len(),
        us(0.5),
        us(0.99),
        us(0.999),
        us(1.0),
    );
    println!(
        "{{\"clients\": {}, \"rate_hz\": {}, \"seconds\": {}, \"work_us\": {}, \"p50_us\": {:.1}, \"p99_us\": {:.1}, \"p999_us\": {:.1}, \"max_us\": {:.1}, \"deadline_misses\": {misses}, \"skipped\": {skipped}, \"stalls_over_500us\": {over_500us}, \"stalls_over_1ms\": {over_1ms}}}",
        args.clients,
        args.rate,
        args.seconds,
        args.work_us,
        us(0.5),
        us(0.99),
        us(0.999),
        us(1.0),
    );
}

/// Polls every slot until `stop`, busy-working `work` per new request; returns how many times
/// the clock jumped by over 500 µs and over 1 ms between two passes.
fn serve(slots: &[Slot], stop: &AtomicBool, work: Duration) -> (u64, u64) {
    let (mut over_500us, mut over_1ms) = (0, 0);
    let mut last = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        for slot in slots {
            let asked = slot.request.load(Ordering::Acquire);
            if asked != slot.answer.load(Ordering::Relaxed) {
                let until = Instant::now() + work;
                while Instant::now() < until {
                    std::hint::spin_loop();
                }
                slot.answer.store(asked, Ordering::SeqCst);
                // Pairs with the client's store of `sleeping` before its last look.
                if slot.sleeping.load(Ordering::SeqCst) {
                    if let Some(client) = slot.client.get() {
                        client.unpark();
                    }
                }
            }
        }
        let now = Instant::now();
        let gap = now - last;
        over_500us += u64::from(gap > Duration::from_micros(500));
        over_1ms += u64::from(gap > Duration::from_millis(1));
        last = now;
        std::thread::yield_now();
    }
    (over_500us, over_1ms)
}

/// Paces `ticks` requests from `start`, one per `period`, each waited for by polling for `spin`
/// and then parking; returns the round trips (ns) and the ticks skipped because the sleep woke a
/// whole period late (as `load` counts them).
fn client(
    slot: &Slot,
    start: Instant,
    period: Duration,
    ticks: u64,
    spin: Duration,
) -> (Vec<u64>, u64) {
    let _ = slot.client.set(std::thread::current());
    let mut round_trips = Vec::with_capacity(ticks as usize);
    let (mut k, mut skipped) = (0u64, 0u64);
    while k < ticks {
        let tick = start + period.mul_f64(k as f64);
        let now = Instant::now();
        if tick > now {
            std::thread::sleep(tick - now);
        }
        let behind = ((Instant::now() - tick).as_secs_f64() / period.as_secs_f64()) as u64;
        if behind >= 1 {
            skipped += behind.min(ticks - k);
            k += behind.min(ticks - k);
            continue;
        }
        let sent = Instant::now();
        slot.request.store(k + 1, Ordering::Release);
        while slot.answer.load(Ordering::Acquire) != k + 1 {
            if sent.elapsed() < spin {
                std::hint::spin_loop();
                continue;
            }
            slot.sleeping.store(true, Ordering::SeqCst);
            while slot.answer.load(Ordering::SeqCst) != k + 1 {
                std::thread::park();
            }
            slot.sleeping.store(false, Ordering::Relaxed);
        }
        round_trips.push((Instant::now() - sent).as_nanos() as u64);
        k += 1;
    }
    (round_trips, skipped)
}

/// Reads the clock in a loop for `run` and prints how often it jumped by more than 50 µs,
/// 100 µs, 500 µs and 1 ms, the longest jump, and the share of the run lost in jumps over 50 µs.
fn hiccups(run: Duration) {
    const LIMITS_US: [u64; 4] = [50, 100, 500, 1000];
    let mut counts = [0u64; 4];
    let (mut longest, mut lost) = (Duration::ZERO, Duration::ZERO);
    let start = Instant::now();
    let mut last = start;
    while last - start < run {
        let now = Instant::now();
        let gap = now - last;
        last = now;
        for (count, limit) in counts.iter_mut().zip(LIMITS_US) {
            *count += u64::from(gap > Duration::from_micros(limit));
        }
        if gap > Duration::from_micros(50) {
            lost += gap;
        }
        longest = longest.max(gap);
    }
    println!(
        "{:.0} s of clock reads: jumps over 50 µs {}, over 100 µs {}, over 500 µs {}, over 1 ms {}; \
         longest {:.1} µs; {:.2} % of the time lost in jumps over 50 µs",
        run.as_secs_f64(),
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        longest.as_secs_f64() * 1e6,
        100.0 * lost.as_secs_f64() / run.as_secs_f64()
    );
    println!(
        "{{\"seconds\": {}, \"over_50us\": {}, \"over_100us\": {}, \"over_500us\": {}, \"over_1ms\": {}, \"longest_us\": {:.1}}}",
        run.as_secs_f64(),
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        longest.as_secs_f64() * 1e6
    );
}
