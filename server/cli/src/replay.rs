//! `rangedik replay`: a session recording re-run through a fresh solver, answer by answer.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use rangedik_daemon::replay::{replay, Recording};

/// The arguments of `rangedik replay`.
#[derive(clap::Args)]
pub struct ReplayArgs {
    /// A session recording (`serve --record DIR` writes one per session).
    pub file: PathBuf,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the recorded goal updates as `rangedik track`'s goal CSV.
    #[arg(long)]
    pub goals: Option<PathBuf>,
    /// Write the recorded answers as `rangedik track`'s output CSV.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `--goals` and `--out`.
fn export(args: &ReplayArgs, recording: &Recording) -> Result<()> {
    if args.goals.is_none() && args.out.is_none() {
        return Ok(());
    }
    let h = &recording.header;
    let robot = rangedik_core::robot::Robot::from_toml_str(&h.robot_config, &h.robot_file, |_| {
        Ok(h.urdf.clone())
    })?;
    if let Some(path) = &args.goals {
        let (csv, widened) =
            rangedik_daemon::replay::goals_csv(recording, robot.model.chains.len());
        std::fs::write(path, csv).with_context(|| format!("cannot write {}", path.display()))?;
        if widened > 0 {
            eprintln!(
                "note: {widened} goal rows had a range asymmetric about the goal or a preferred \
                 value, which a goal CSV cannot hold: written as the smallest symmetric range \
                 containing it"
            );
        }
    }
    if let Some(path) = &args.out {
        let csv = rangedik_daemon::replay::answers_csv(recording, robot.model.dof());
        std::fs::write(path, csv).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

/// Replays; fails (exit status 1) when an answer differs.
pub fn run(args: ReplayArgs) -> Result<()> {
    let file = args.file.display().to_string();
    let recording = Recording::read(&args.file)?;
    let report = replay(&recording, &file)?;
    let h = &recording.header;
    export(&args, &recording)?;
    let divergence = report.first_divergence.as_ref().map(|d| {
        serde_json::json!({
            "tick": d.tick,
            "sequence": d.sequence,
            "joints": d.joints.iter().map(|(j, a, b)| serde_json::json!({
                "joint": j, "recorded": a, "replayed": b, "difference": b - a,
            })).collect::<Vec<_>>(),
            "fields": d.fields,
        })
    });
    if args.json {
        let summary = serde_json::json!({
            "file": file,
            "session": h.session,
            "robot": h.robot,
            "daemon_version": h.daemon_version,
            "ticks": report.ticks,
            "matched": report.matched,
            "budget_cut_replayed": report.cut_replayed,
            "budget_cut_by_clock": report.cut_by_clock,
            "first_divergence": divergence,
            "gap_at_tick": report.gap_at,
            "closed": recording.closed.is_some(),
            "truncated": recording.truncated,
        });
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{file}: session {} on {} (daemon {}), {} ticks",
            h.session, h.robot, h.daemon_version, report.ticks
        );
        println!(
            "  {} of {} answers match bit for bit ({} budget-cut ticks repeated at their deadline check{})",
            report.matched,
            report.ticks,
            report.cut_replayed,
            if report.cut_by_clock > 0 {
                format!(", {} PANOC ticks cut by its clock cannot be", report.cut_by_clock)
            } else {
                String::new()
            }
        );
        if let Some(d) = &report.first_divergence {
            println!(
                "  first divergence: tick {} (sequence {}): fields {:?}",
                d.tick, d.sequence, d.fields
            );
            for (j, a, b) in &d.joints {
                println!(
                    "    joint {j}: recorded {a:.17e}, replayed {b:.17e} ({:+.3e})",
                    b - a
                );
            }
        }
        if let Some(k) = report.gap_at {
            println!("  the recording dropped events before tick {k} (a full queue): compared up to there");
        }
        match (&recording.closed, &recording.truncated) {
            (Some(c), _) => println!("  closed: {} ticks recorded, {} events dropped", c.ticks, c.dropped),
            (None, Some(why)) => println!(
                "  the file ends inside a chunk ({why}): the daemon stopped while recording (at most the last {} ms are lost)",
                rangedik_daemon::recording::FLUSH_PERIOD.as_millis()
            ),
            (None, None) => println!("  the file has no close: the session was still running, or the daemon was killed"),
        }
    }
    if report.first_divergence.is_some() {
        bail!("an answer differs from the recorded one");
    }
    Ok(())
}
