//! `brb`: the command line. Parsing here, the work in the library (`brb::cli`).

use brb::cli::{self, CliError};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "brb",
    version,
    about = "Simulator of the rubber-band-driven biomimetic robotic butterfly"
)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene file (and its includes) without running it.
    Check {
        scene: PathBuf,
        /// Override a scene value: `--set abdomen.m2_g=2.0`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run scenes headless: print a summary each, write DIR/NAME.csv and the rerun
    /// recording DIR/NAME.rrd.
    Run {
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Output folder for the CSV.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Simulated time, s (overrides sim.duration_s).
        #[arg(long)]
        duration: Option<f64>,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Print the metrics as one JSON object.
        #[arg(long)]
        json: bool,
        /// Do not write DIR/NAME.rrd.
        #[arg(long)]
        no_record: bool,
        /// Stream the recording to a running rerun viewer (default 127.0.0.1:9876).
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:9876")]
        connect: Option<String>,
        /// Start the rerun viewer and stream the recording to it.
        #[arg(long)]
        spawn: bool,
    },
    /// The paper's clamped-bench analyses (Figs. theta, amended, moment): runs the bench
    /// variants in parallel, writes tables, JSON, PNG plots and CSVs to DIR.
    BenchStudy {
        #[arg(long, default_value = "out/bench-study")]
        out: PathBuf,
        /// Simulated time per run, s (overrides sim.duration_s).
        #[arg(long)]
        duration: Option<f64>,
        /// Override a scene value in every run (each variant's own overrides come after).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Runs in parallel (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Folder with the bench scenes.
        #[arg(long, default_value = "scenes")]
        scenes: PathBuf,
    },
}

fn main() -> ExitCode {
    let args = Args::parse();
    match execute(args.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("brb: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn execute(command: Command) -> Result<(), CliError> {
    match command {
        Command::Check { scene, set } => {
            let model = cli::load_model(&scene, &set, None)?;
            println!(
                "{}: ok ({} steps of {} s)",
                scene.display(),
                model.steps(),
                model.sim.dt
            );
            Ok(())
        }
        Command::Run {
            scenes,
            out,
            duration,
            set,
            json,
            no_record,
            connect,
            spawn,
        } => {
            let view = cli::View {
                file: !no_record,
                connect,
                spawn,
            };
            // Every scene is checked before any runs, so bad input writes nothing.
            let models = scenes
                .iter()
                .map(|s| cli::load_model(s, &set, duration))
                .collect::<Result<Vec<_>, _>>()?;
            let mut results = models
                .iter()
                .map(|m| cli::run(m, Some(&out), &view))
                .collect::<Result<Vec<_>, _>>()?;
            cli::fill_lift_gains(&models, &mut results, &set, duration)?;
            for result in &results {
                if json {
                    let line = serde_json::to_string(&result.metrics).expect("metrics serialize");
                    println!("{line}");
                } else {
                    println!("{}", cli::summary(&result.metrics));
                    for p in result.csv.iter().chain(&result.rrd) {
                        println!("wrote {}", p.display());
                    }
                }
            }
            Ok(())
        }
        Command::BenchStudy {
            out,
            duration,
            set,
            jobs,
            scenes,
        } => {
            if jobs == Some(0) {
                return Err(CliError::Usage(
                    "--jobs 0: at least one run at a time".into(),
                ));
            }
            let opts = brb::study::StudyOptions {
                out: out.clone(),
                scenes,
                duration,
                sets: set,
                jobs,
                ..Default::default()
            };
            let report = brb::study::run(&opts)?;
            for f in &report.files {
                println!("wrote {}", out.join(f).display());
            }
            Ok(())
        }
    }
}
