//! `brb`: the command line. Parsing here, the work in the library (`brb::commands`), the exit
//! status from the error's variant.

use brb::analysis::mocap::Correction;
use brb::commands::runner::View;
use brb::commands::{self, Error};
use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `println!` that hands a failed write to stdout back as [`Error::Stdout`] instead of
/// panicking, so that a closed pipe ends `brb` quietly.
macro_rules! out {
    ($($arg:tt)*) => {
        put(format_args!("{}\n", format_args!($($arg)*)))?
    };
}

/// Writes to stdout; see [`out!`].
fn put(text: std::fmt::Arguments) -> Result<(), Error> {
    std::io::stdout()
        .lock()
        .write_fmt(text)
        .map_err(Error::Stdout)
}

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

/// The runs of a command that runs a scene many times: how many at once, how long, with what.
#[derive(clap::Args)]
struct RunsArgs {
    /// Runs in parallel (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Simulated time per run, s (overrides sim.duration_s).
    // Hyphen values, not clap's negative numbers, which take `-1e-300` for a flag: a number
    // out of range then gets brb's own error, naming the flag (as --speed and --settle do).
    #[arg(long, allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Override a scene value in every run: `--set abdomen.m2_g=2.0`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// A grid (or random draw) of scene values: `brb sweep`'s runs, `brb compare`'s ensemble.
#[derive(clap::Args)]
struct GridArgs {
    /// A scene key and its values: N evenly spaced from START to STOP (START:STOP with
    /// --trials). Repeat for a grid over several keys.
    #[arg(long = "vary", value_name = "KEY=START:STOP:N")]
    vary: Vec<String>,
    /// Draw this many random points (uniform in each range) instead of the grid.
    #[arg(long)]
    trials: Option<usize>,
    /// Seed of the random trials (default 0).
    #[arg(long)]
    seed: Option<u64>,
}

impl GridArgs {
    fn axes(&self) -> Result<Vec<commands::sweep::Axis>, Error> {
        self.vary
            .iter()
            .map(String::as_str)
            .map(commands::sweep::Axis::parse)
            .collect()
    }

    /// The release ensemble these axes make, if any were given.
    fn ensemble(
        &self,
        progress: bool,
    ) -> Result<Option<commands::ensemble::EnsembleOptions>, Error> {
        if self.vary.is_empty() && self.trials.is_none() && self.seed.is_none() {
            return Ok(None);
        }
        Ok(Some(commands::ensemble::EnsembleOptions {
            axes: self.axes()?,
            trials: self.trials,
            seed: self.seed,
            releases: Vec::new(),
            progress,
        }))
    }
}

/// Where a run's rerun recording goes.
#[derive(clap::Args)]
struct ViewArgs {
    /// Do not write the .rrd recording.
    #[arg(long)]
    no_record: bool,
    /// Stream the recording to a running rerun viewer (default 127.0.0.1:9876).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:9876")]
    connect: Option<String>,
    /// Start the rerun viewer and stream the recording to it.
    #[arg(long)]
    spawn: bool,
}

impl From<ViewArgs> for View {
    fn from(v: ViewArgs) -> Self {
        View {
            file: !v.no_record,
            connect: v.connect,
            spawn: v.spawn,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene file (and its includes) without running it.
    Check {
        /// The scene file (TOML; its includes are read too).
        scene: PathBuf,
        /// Override a scene value: `--set abdomen.m2_g=2.0`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run scenes headless: print a summary each, write DIR/NAME.csv and the rerun
    /// recording DIR/NAME.rrd.
    Run {
        /// The scene files, run in order.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Output folder for the CSV.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Simulated time, s (overrides sim.duration_s).
        #[arg(long, allow_hyphen_values = true)]
        duration: Option<f64>,
        /// Override a scene value in every scene: `--set abdomen.m2_g=2.0`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Print the metrics as one JSON object.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        view: ViewArgs,
    },
    /// The paper's clamped-bench analyses (Figs. theta, amended, moment): runs the bench
    /// variants in parallel, writes tables, JSON, PNG plots and CSVs to DIR. Each variant's
    /// own overrides come after `--set`.
    BenchStudy {
        /// Output folder.
        #[arg(long, default_value = "out/bench-study")]
        out: PathBuf,
        #[command(flatten)]
        runs: RunsArgs,
        /// Folder with the bench scenes.
        #[arg(long, default_value = "scenes")]
        scenes: PathBuf,
    },
    /// Runs one scene over a grid (or random trials) of values of its keys, in parallel:
    /// one row of metrics per run in DIR/sweep.csv (DIR/sweep.K-of-N.csv for a shard).
    Sweep {
        /// The scene every run starts from.
        scene: PathBuf,
        #[command(flatten)]
        grid: GridArgs,
        /// Run only the K-th (1..=N) of N round-robin parts of the sweep.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Run only the runs that DIR's journal of this same sweep lacks (after a kill, a
        /// time limit, a pre-empted node), then write the whole CSV.
        #[arg(long)]
        resume: bool,
        /// Output folder (the sweep's CSV, its journal and its timing).
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        #[command(flatten)]
        runs: RunsArgs,
    },
    /// Joins the shards of a sweep (their CSVs) into one CSV ordered by run.
    Merge {
        /// The shards' CSVs (`sweep.K-of-N.csv`), in any order.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The merged CSV.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
    },
    /// Run scenes in parallel and compare them: one table (rows: metrics, columns: scenes),
    /// DIR/comparison.{csv,json}, PNG plots of the flights, each scene's CSV. With --vary, every
    /// scene flies again from each point of that grid (the release ensemble): means, spreads
    /// and paired sign tests, DIR/ensemble.csv.
    Compare {
        /// The scene files, one column each.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        #[command(flatten)]
        grid: GridArgs,
        /// A folder of motion-capture trials named after the abdomen configurations
        /// (`none.csv`, `fixed.csv`, `undulating.csv`): each scene flies from its trial's
        /// let-go state, and the trial stands beside it in the table, the plots and the
        /// recording. With --vary, each also flies from its let-go at each point, over keys
        /// the let-go does not set (crank.start_deg: where in the beat it is let go).
        #[arg(long, value_name = "DIR")]
        mocap: Option<PathBuf>,
        /// A release ensemble of measured releases: every scene flies from the let-go state
        /// of every trial in DIR (a folder of motion-capture CSVs, or one file; repeat for
        /// more), whatever robot flew it; with --vary, from each let-go at each point
        /// (crank.start_deg: the beat's phase at the let-go). DIR/ensemble.csv, as with --vary.
        #[arg(long, value_name = "DIR", conflicts_with = "mocap")]
        releases: Vec<PathBuf>,
        /// How the trials' reference attitude quat_avg is removed (see `brb validate`).
        #[arg(long, value_enum, default_value_t = Correction::Left)]
        correction: Correction,
        /// With --mocap: release each scene as the scene says, not as its trial let go.
        #[arg(long)]
        scene_release: bool,
        /// With --mocap: hold each flight to its trial's pitch (see `brb validate
        /// --hold-pitch`): the loads at the trials' attitudes.
        #[arg(long, conflicts_with = "scene_release", requires = "mocap")]
        hold_pitch: bool,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Print the comparison as JSON instead of the table.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        runs: RunsArgs,
        #[command(flatten)]
        view: ViewArgs,
    },
    /// Run a free-flight scene and compare it with a motion-capture trial: a table
    /// sim | trial, DIR/validate-NAME.{csv,json}, PNG plots of both flights overlaid, and the
    /// recording DIR/validate-NAME.rrd with the trial beside the simulation.
    Validate {
        /// A free-flight scene.
        scene: PathBuf,
        /// The trial, in the motion-capture CSV format (assets/mocap/README.md).
        #[arg(long, required = true)]
        mocap: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// How the reference attitude quat_avg is removed: left = conj(quat_avg) q (the
        /// authors'), right = q conj(quat_avg), none.
        #[arg(long, value_enum, default_value_t = Correction::Left)]
        correction: Correction,
        /// Print the validation as JSON instead of the table.
        #[arg(long)]
        json: bool,
        /// Simulated time, s (overrides sim.duration_s).
        #[arg(long, allow_hyphen_values = true)]
        duration: Option<f64>,
        /// Override a scene value: `--set abdomen.m2_g=2.0`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Release the flight as the scene says (`flight.release_*`) instead of in the trial's
        /// let-go state, and compare it with the trial from the start of its throw.
        #[arg(long)]
        scene_release: bool,
        /// Make the flight follow the trial's pitch (below the wing beats) with a stiff servo
        /// on the fuselage, its translation free: the flight the loads give at the trial's
        /// attitude, and the pitching moment they lack to fly it.
        #[arg(long, conflicts_with = "scene_release")]
        hold_pitch: bool,
        #[command(flatten)]
        view: ViewArgs,
    },
    /// The robot clamped in a steady wind at a range of angles of attack: cycle-mean lift,
    /// thrust and pitching moment about the centre of mass, the trim angle and the static
    /// margin. With --out, DIR/tunnel.{csv,json}.
    Tunnel {
        /// A free-flight scene (flown clamped).
        scene: PathBuf,
        /// Air speed, m/s.
        #[arg(long, allow_hyphen_values = true)]
        speed: f64,
        /// Angles of attack, deg: FIRST:LAST:N.
        #[arg(long, default_value = "-10:40:6", allow_hyphen_values = true)]
        aoa: String,
        /// Averages start at the first stroke maximum after this share of the duration.
        #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
        settle: f64,
        /// Also write DIR/tunnel.{csv,json}.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the result as JSON instead of the table.
        #[arg(long)]
        json: bool,
        /// Break the loads down by spanwise strip: where along the span the moment's change
        /// with the angle comes from (and DIR/tunnel-strips.csv).
        #[arg(long)]
        strips: bool,
        /// Where the robot's centre of mass would have to be to trim at this angle of
        /// attack, deg (inside --aoa): for each height it is moved up by, how far forward,
        /// and the stiffness that trim has.
        #[arg(long, allow_hyphen_values = true)]
        trim_at: Option<f64>,
        /// The heights of --trim-at, mm above the centre of mass: FIRST:LAST:N.
        #[arg(long, default_value = "-40:40:9", allow_hyphen_values = true)]
        heights_mm: String,
        #[command(flatten)]
        runs: RunsArgs,
    },
    /// Identify a free-flight scene's unknown parameters from motion-capture trials: a
    /// seeded particle swarm (or Nelder-Mead) over the box of --param ranges, each candidate
    /// flown from each trial's let-go; DIR/fit.toml (a scene layer of the fitted values),
    /// DIR/fit.csv (every evaluation), DIR/fit.json (best point, terms, uncertainties), plots.
    Fit {
        /// The free-flight scene whose keys are fitted.
        scene: PathBuf,
        /// A trial the objective is made of (repeat); one named none/fixed/undulating flies
        /// that abdomen configuration.
        #[arg(long = "mocap", required = true, value_name = "TRIAL.csv")]
        mocap: Vec<PathBuf>,
        /// A parameter and its bounds: a dotted scene key as --set takes it (repeat).
        #[arg(
            long = "param",
            required = true,
            value_name = "KEY=LOW:HIGH",
            allow_hyphen_values = true
        )]
        param: Vec<String>,
        /// Which terms the objective sums: the flight metrics, the trajectory curves, or all.
        #[arg(long, value_enum, default_value_t = commands::fit::Objective::All)]
        objective: commands::fit::Objective,
        /// The optimiser.
        #[arg(long, value_enum, default_value_t = commands::fit::Method::SwarmNm)]
        method: commands::fit::Method,
        /// A trial scored at the best point and never used in the objective (repeat).
        #[arg(long, value_name = "TRIAL.csv")]
        holdout: Vec<PathBuf>,
        /// Also fit on all trials but one, for each in turn, and score the one left out.
        #[arg(long)]
        leave_one_out: bool,
        /// Flights (evaluations) the search may spend.
        #[arg(long, default_value_t = 200)]
        max_evals: usize,
        /// Seed of the swarm.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// How the trials' reference attitude quat_avg is removed (see `brb validate`).
        #[arg(long, value_enum, default_value_t = Correction::Left)]
        correction: Correction,
        /// Fly the scene's own release, compared with each trial from the start of its throw.
        #[arg(long)]
        scene_release: bool,
        /// Hold each flight to its trial's pitch (see `brb validate --hold-pitch`): the
        /// translation alone is fitted; the pitch's terms leave the objective and the flapping
        /// frequencies come from the strokes.
        #[arg(long, conflicts_with = "scene_release")]
        hold_pitch: bool,
        /// Fly each candidate at every point of this grid of an unmeasured key and score the
        /// mean of the points' objectives (repeat for a grid of several keys), e.g. the beat's
        /// phase at the let-go: --average crank.start_deg=0:270:4.
        #[arg(long, value_name = "KEY=START:STOP:N", allow_hyphen_values = true)]
        average: Vec<String>,
        /// Output folder.
        #[arg(long, default_value = "out/fit")]
        out: PathBuf,
        /// Print the report as JSON instead of the table.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        runs: RunsArgs,
    },
    /// Read motion-capture trials and print their flight metrics (no simulation).
    Mocap {
        /// Trial CSVs (`time, x, y, z, qx, qy, qz, qw`); `quat_avg.csv` beside them is the reference attitude.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// How the reference attitude quat_avg is removed (see `brb validate`).
        #[arg(long, value_enum, default_value_t = Correction::Left)]
        correction: Correction,
        /// Print the metrics as JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let args = Args::parse();
    match execute(args.command) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader has what it wanted (`brb run --json | head -1`), as ripgrep treats it.
        Err(Error::Stdout(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("brb: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn execute(command: Command) -> Result<(), Error> {
    match command {
        Command::Check { scene, set } => {
            out!("{}", commands::run::check(&scene, &set)?);
        }
        Command::Run {
            scenes,
            out,
            duration,
            set,
            json,
            view,
        } => {
            let opts = commands::run::RunOptions {
                scenes,
                out,
                duration,
                sets: set,
                view: view.into(),
            };
            let results = commands::run::run(&opts)?;
            for result in &results {
                if json {
                    let line = serde_json::to_string(&result.metrics).expect("metrics serialize");
                    out!("{line}");
                } else {
                    out!("{}", commands::runner::summary(&result.metrics));
                    for p in result.csv.iter().chain(&result.rrd) {
                        out!("wrote {}", p.display());
                    }
                }
            }
            let stalled: Vec<String> = results
                .iter()
                .filter(|r| r.metrics.stalled)
                .map(|r| r.metrics.scene.clone())
                .collect();
            if !stalled.is_empty() {
                return Err(Error::Stalled(stalled));
            }
        }
        Command::BenchStudy { out, runs, scenes } => {
            let opts = commands::study::StudyOptions {
                out: out.clone(),
                scenes,
                duration: runs.duration,
                sets: runs.set,
                jobs: runs.jobs,
                ..Default::default()
            };
            let report = commands::study::run(&opts)?;
            out!("{}", report.markdown);
            for f in &report.files {
                out!("wrote {}", out.join(f).display());
            }
        }
        Command::Sweep {
            scene,
            grid,
            shard,
            resume,
            out,
            runs,
        } => {
            let opts = commands::sweep::SweepOptions {
                scene,
                axes: grid.axes()?,
                trials: grid.trials,
                seed: grid.seed,
                jobs: runs.jobs,
                shard: shard
                    .as_deref()
                    .map(commands::sweep::Shard::parse)
                    .transpose()?,
                out,
                duration: runs.duration,
                sets: runs.set,
                progress: true,
                resume,
            };
            let report = commands::sweep::run(&opts)?;
            if report.resumed > 0 {
                out!(
                    "resumed {} of {} runs from the journal",
                    report.resumed,
                    report.runs
                );
            }
            if report.failed > 0 {
                eprintln!(
                    "brb: {} of {} runs failed: see the status and error columns",
                    report.failed, report.runs
                );
            }
            out!("wrote {} ({} runs)", report.csv.display(), report.runs);
            out!("wrote {}", report.timing.display());
        }
        Command::Fit {
            scene,
            mocap,
            param,
            objective,
            method,
            holdout,
            leave_one_out,
            max_evals,
            seed,
            correction,
            scene_release,
            hold_pitch,
            average,
            out,
            json,
            runs,
        } => {
            // The provenance the layer records: the command as typed, without the binary's path.
            let command = std::iter::once("brb".to_string())
                .chain(std::env::args().skip(1))
                .collect::<Vec<_>>()
                .join(" ");
            let opts = commands::fit::FitOptions {
                scene,
                mocap,
                holdout,
                params: param,
                sets: runs.set,
                duration: runs.duration,
                objective,
                method,
                leave_one_out,
                out: out.clone(),
                jobs: runs.jobs,
                max_evals,
                seed,
                correction,
                scene_release,
                hold_pitch,
                average,
                progress: true,
            };
            let report = commands::fit::run(&opts, &command)?;
            if json {
                out!(
                    "{}",
                    serde_json::to_string_pretty(&report).expect("serializes")
                );
            } else {
                put(format_args!("{}", commands::fit::table(&report)))?;
                let (data, plots): (Vec<&String>, Vec<&String>) = report
                    .files
                    .iter()
                    .partition(|f| !f.ends_with(".png") && !f.ends_with(".svg"));
                for f in data {
                    out!("wrote {}", out.join(f).display());
                }
                out!(
                    "wrote {} plots (PNG and SVG) in {}: fit-history, fit-TRIAL-*",
                    plots.len(),
                    out.display()
                );
            }
        }
        Command::Merge { inputs, out } => {
            let runs = commands::sweep::merge(&inputs, &out)?;
            out!("wrote {} ({runs} runs)", out.display());
        }
        Command::Compare {
            scenes,
            grid,
            mocap,
            releases,
            correction,
            scene_release,
            hold_pitch,
            out,
            json,
            runs,
            view,
        } => {
            let opts = commands::compare::CompareOptions {
                scenes,
                out: out.clone(),
                sets: runs.set,
                duration: runs.duration,
                jobs: runs.jobs,
                view: view.into(),
                // --releases alone is an ensemble too, drawn with the same progress bar.
                ensemble: grid.ensemble(!json)?.or_else(|| {
                    (!releases.is_empty()).then(|| commands::ensemble::EnsembleOptions {
                        progress: !json,
                        ..Default::default()
                    })
                }),
                trials: mocap,
                correction,
                scene_release,
                hold_pitch,
                releases,
            };
            let (c, _) = commands::compare::run(&opts)?;
            report(json, &c, &commands::compare::table(&c), &out, &c.files)?;
        }
        Command::Validate {
            scene,
            mocap,
            out,
            correction,
            json,
            duration,
            set,
            scene_release,
            hold_pitch,
            view,
        } => {
            let opts = commands::validate::ValidateOptions {
                scene,
                mocap,
                out: out.clone(),
                correction,
                sets: set,
                duration,
                view: view.into(),
                scene_release,
                hold_pitch,
            };
            let v = commands::validate::run(&opts)?;
            report(json, &v, &commands::validate::table(&v), &out, &v.files)?;
        }
        Command::Tunnel {
            scene,
            speed,
            aoa,
            settle,
            out,
            json,
            strips,
            trim_at,
            heights_mm,
            runs,
        } => {
            let opts = commands::tunnel::TunnelOptions {
                scene,
                sets: runs.set,
                speed,
                aoa_deg: commands::tunnel::parse_spaced("--aoa", &aoa)?,
                duration: runs.duration,
                settle,
                jobs: runs.jobs,
                out: out.clone(),
                strips,
                trim_at,
                heights_mm: commands::tunnel::parse_spaced("--heights-mm", &heights_mm)?,
            };
            let t = commands::tunnel::run(&opts)?;
            let out = out.unwrap_or_default();
            report(json, &t, &commands::tunnel::table(&t), &out, &t.files)?;
        }
        Command::Mocap {
            files,
            correction,
            json,
        } => {
            let c = commands::mocap::trials(&files, correction)?;
            report(json, &c, &commands::compare::table(&c), Path::new(""), &[])?;
        }
    }
    Ok(())
}

/// Prints a command's result: as one JSON object, or as its table and the files it wrote
/// (relative to `out`).
fn report(
    json: bool,
    value: &impl serde::Serialize,
    table: &str,
    out: &Path,
    files: &[String],
) -> Result<(), Error> {
    if json {
        out!("{}", serde_json::to_string(value).expect("serializes"));
    } else {
        put(format_args!("{table}"))?;
        for f in files {
            out!("wrote {}", out.join(f).display());
        }
    }
    Ok(())
}
