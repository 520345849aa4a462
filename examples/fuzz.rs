//! Structured fuzzing of the scene loader and the mesh importers for as
//! long as asked: the generators and checks of `tests/fuzz.rs`
//! (`glint::testing::fuzz`), case after case until the time is up.
//!
//! ```text
//! cargo build --release && cargo run --release --example fuzz -- --minutes 5 [--seed S]
//! cargo run --release --example fuzz -- --seed S --case N    # one case again, kept
//! ```
//!
//! Each round runs a scene case and a mesh case in this process and, every
//! tenth round, one of each through the `glint` binary (the one beside this
//! example's folder, `target/release/glint`, or `--glint PATH`; without
//! one, those are skipped with a note). Failing cases are kept under
//! `fuzz-failures/<seed>-<case>-<kind>/` with a `case.txt` saying what was
//! done to which seed. A case that gives no answer ends the run (its
//! thread cannot be stopped); one that aborts the process (a failed
//! allocation, a stack overflow) leaves `running.txt` naming it in the
//! workspace, `glint-fuzz-example-<process>-0` in the temporary folder,
//! for `--case` to repeat.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use glint::testing::fuzz::mesh::MeshFuzzer;
use glint::testing::fuzz::scene::SceneFuzzer;
use glint::testing::fuzz::{self, case_rng, with_stack, Case, Tally, Workspace};
use glint::testing::Scratch;

#[path = "../tests/common/fuzz_loaders.rs"]
mod loaders;
use loaders::loader;

/// How long one case may take in this process.
const LIMIT: Duration = Duration::from_secs(10);

/// How long one run of the binary may take.
const BINARY_LIMIT: Duration = Duration::from_secs(20);

/// Rounds per pair of cases through the binary.
const BINARY_EVERY: u64 = 10;

/// The command line.
struct Args {
    minutes: f64,
    seed: u32,
    case: Option<u64>,
    glint: Option<PathBuf>,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args { minutes: 1.0, seed: 1, case: None, glint: None };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--minutes" => args.minutes = value()?.parse().map_err(|e| format!("--minutes: {e}"))?,
            "--seed" => args.seed = value()?.parse().map_err(|e| format!("--seed: {e}"))?,
            "--case" => args.case = Some(value()?.parse().map_err(|e| format!("--case: {e}"))?),
            "--glint" => args.glint = Some(PathBuf::from(value()?)),
            "-h" | "--help" => {
                return Err("usage: fuzz [--minutes N] [--seed S] [--case N] [--glint PATH]".to_string());
            }
            other => return Err(format!("unknown argument {other} (try --help)")),
        }
    }
    if !(args.minutes.is_finite() && args.minutes >= 0.0) {
        return Err(format!("--minutes must be a number of minutes, not {}", args.minutes));
    }
    Ok(args)
}

/// The `glint` binary: `--glint`, or the one beside this example's folder.
fn find_glint(given: Option<PathBuf>) -> Option<PathBuf> {
    given.or_else(|| {
        let exe = std::env::current_exe().ok()?;
        let beside = exe.parent()?.parent()?.join(format!("glint{}", std::env::consts::EXE_SUFFIX));
        beside.is_file().then_some(beside)
    })
}

/// The three kinds of cases and their tallies.
#[derive(Default)]
struct Tallies {
    scene: Tally,
    mesh: Tally,
    binary: Tally,
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(args) => args,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let failures = repo.join("fuzz-failures");
    let scratch = Scratch::new("fuzz-example");
    let ws = Workspace::new(scratch.path(), repo).expect("the workspace must be copied");
    let scenes = SceneFuzzer::new(repo).expect("the scenes must be read");
    let meshes = MeshFuzzer::new(repo).expect("the meshes must be read");
    let glint = find_glint(args.glint.clone());
    match &glint {
        Some(exe) => println!("binary cases: {}", exe.display()),
        None => println!("binary cases skipped: no target/release/glint (run `cargo build --release` first)"),
    }
    println!(
        "seed {}: {} scene seeds, {} mesh seeds, {} minutes",
        args.seed,
        scenes.seed_count(),
        meshes.seed_count(),
        args.minutes
    );

    let deadline = Instant::now() + Duration::from_secs_f64(args.minutes * 60.0);
    let start = Instant::now();
    let (tallies, hung) = with_stack(|| {
        let mut t = Tallies::default();
        let rounds: Box<dyn Iterator<Item = u64>> = match args.case {
            Some(n) => Box::new(std::iter::once(n)),
            None => Box::new(0..),
        };
        for i in rounds {
            if args.case.is_none() && Instant::now() >= deadline {
                break;
            }
            let mut runs: Vec<(&str, Case)> = vec![
                (
                    "scene",
                    scenes.case(&mut case_rng(args.seed, i), &format!("seed {} scene case {i}", args.seed), false),
                ),
                ("mesh", meshes.case(&mut case_rng(args.seed, i), &format!("seed {} mesh case {i}", args.seed))),
            ];
            if glint.is_some() && (i % BINARY_EVERY == 0 || args.case.is_some()) {
                let mut rng = case_rng(args.seed ^ 0xb1, i);
                let name = format!("seed {} binary scene case {i}", args.seed);
                runs.push(("binary scene", scenes.case(&mut rng, &name, true)));
                let name = format!("seed {} binary mesh case {i}", args.seed);
                runs.push(("binary mesh", meshes.case(&mut rng, &name)));
            }
            for (kind, case) in runs {
                let t0 = Instant::now();
                let verdict = match (kind, &glint) {
                    ("scene" | "mesh", _) => fuzz::run_in_process(&ws, &case, loader(&case), LIMIT),
                    (_, Some(exe)) => fuzz::run_binary(&ws, &case, exe, BINARY_LIMIT),
                    (_, None) => continue,
                };
                let hung = matches!(&verdict, Err(e) if e.starts_with("no answer"));
                if verdict.is_err() || args.case.is_some() {
                    let folder = failures.join(format!("{}-{i}-{}", args.seed, kind.replace(' ', "-")));
                    let kept = match case.save(&folder) {
                        Ok(()) => format!("kept in {}", folder.display()),
                        Err(e) => format!("not kept: {e}"),
                    };
                    match &verdict {
                        Err(e) => println!("FAILED {}: {e}\n  {kept}", case.label),
                        Ok(outcome) => println!("{}: {outcome:?}\n  {kept}", case.label),
                    }
                }
                let seconds = t0.elapsed().as_secs_f64();
                match kind {
                    "scene" => t.scene.add(&case, verdict, seconds),
                    "mesh" => t.mesh.add(&case, verdict, seconds),
                    _ => t.binary.add(&case, verdict, seconds),
                }
                if hung {
                    return (t, true);
                }
            }
        }
        (t, false)
    });

    println!("after {:.1} min:", start.elapsed().as_secs_f64() / 60.0);
    println!("  scene (in process): {}", tallies.scene);
    println!("  mesh (in process):  {}", tallies.mesh);
    println!("  binary:             {}", tallies.binary);
    if hung {
        println!("stopped: a case gave no answer (its thread still runs)");
    }
    let failed = tallies.scene.failures.len() + tallies.mesh.failures.len() + tallies.binary.failures.len();
    if failed > 0 {
        // Returning ends the process, and with it a thread still on a hung case
        println!("{failed} failing cases kept under {}", failures.display());
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
