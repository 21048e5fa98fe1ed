//! The divergence watch through the binary: a run that blows up stops with exit 1, says
//! when, what and where, and keeps what it recorded as `NAME.partial.csv` and
//! `NAME.partial.rrd` only.

mod common;

use std::path::PathBuf;

struct Diverged {
    stderr: String,
    partial_rows: usize,
}

/// Runs the undulating bench with `sets` into a fresh folder holding a stale `NAME.csv`
/// from an earlier run; asserts the divergence contract and returns what it said.
fn diverge(tag: &str, sets: &[&str]) -> Diverged {
    let out: PathBuf = common::temp_dir(&format!("diverge-{tag}"));
    std::fs::create_dir_all(&out).unwrap();
    let stale = out.join("bench-undulating.csv");
    std::fs::write(&stale, "t_s\n0\n").unwrap();
    let mut args = vec![
        "run".to_string(),
        "scenes/bench-undulating.toml".into(),
        "--duration".into(),
        "0.05".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push(s.to_string());
    }
    let o = common::brb(&args);
    let stderr = common::stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{sets:?}: {stderr}");
    assert!(stderr.contains("diverged at t = "), "{stderr}");
    assert!(stderr.contains("bench-undulating.partial.csv"), "{stderr}");
    let partial = out.join("bench-undulating.partial.csv");
    let text = std::fs::read_to_string(&partial).expect("the partial recording is kept");
    assert!(text.starts_with("t_s,"), "{text}");
    assert!(
        !stale.exists(),
        "a complete-looking NAME.csv was left beside the partial one"
    );
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "bench-undulating.partial.csv",
            "bench-undulating.partial.rrd"
        ],
        "{names:?}"
    );
    let partial_rows = text.lines().count() - 1;
    let _ = std::fs::remove_dir_all(&out);
    Diverged {
        stderr,
        partial_rows,
    }
}

/// The time the error names, s.
fn t_of(stderr: &str) -> f64 {
    let i = stderr.find("diverged at t = ").unwrap() + "diverged at t = ".len();
    stderr[i..].split(' ').next().unwrap().parse().unwrap()
}

/// The error names one of the watch's quantities and, with it, where it sits and a cause.
fn names_one_of(stderr: &str, quantities: &[&str], hint: &str) {
    assert!(
        quantities.iter().any(|q| stderr.contains(q)),
        "none of {quantities:?}: {stderr}"
    );
    assert!(stderr.contains(hint), "no hint `{hint}`: {stderr}");
}

/// The example: a hinge stiffness of 1e3 N m/rad (1e6 mN m/rad). The hinges' rest
/// is the flat thorax, so released at the top dead centre they hold about 1.1 kJ, which snaps
/// the linkage within a millisecond: faster than a step sized by the crank's turn alone can
/// follow. The energy watch catches the energy the solver then makes or loses, and says
/// which. (The robot file's rule, which also bounds the crank angle's error, shortens the
/// step through the snap and follows it: `the_crank_error_rule_follows_a_snapping_thorax`.)
#[test]
fn a_stiff_thorax_is_stopped_by_the_energy_watch() {
    let d = diverge(
        "stiff",
        &[
            "thorax.k_mnm_per_rad=1e6",
            "sim.step_rule=crank_turn",
            "sim.max_crank_step_deg=0.5",
        ],
    );
    let t = t_of(&d.stderr);
    assert!(t > 0.0 && t < 1e-3, "caught at t = {t} s: {}", d.stderr);
    names_one_of(
        &d.stderr,
        &[
            "mechanical energy grew without a source",
            "mechanical energy fell without a sink",
            "drifted",
        ],
        "sim.dt_s",
    );
    if d.stderr.contains("grew without a source") {
        assert!(d.stderr.contains("most of it is the"), "{}", d.stderr);
    }
    assert!(d.partial_rows >= 2, "{} rows", d.partial_rows);
}

/// Far stiffer still, the linkage flies apart in the first steps: the drift or the
/// joint-range watch, whichever sees it first.
#[test]
fn a_linkage_flying_apart_is_stopped() {
    let d = diverge("range", &["thorax.k_mnm_per_rad=1e9"]);
    assert!(t_of(&d.stderr) < 1e-3, "{}", d.stderr);
    names_one_of(
        &d.stderr,
        &["outside what the linkage allows", "drifted"],
        "sim.substeps",
    );
}

/// The largest step the scene allows with one substep of one iteration: the closures come
/// apart, or the solver makes or destroys energy, within 10 ms.
#[test]
fn a_coarse_solver_is_stopped() {
    let d = diverge(
        "coarse",
        &["sim.dt_s=1e-3", "sim.substeps=1", "sim.pgs_iterations=1"],
    );
    let t = t_of(&d.stderr);
    assert!(t < 0.01, "caught at t = {t} s");
    names_one_of(
        &d.stderr,
        &[
            "drifted",
            "mechanical energy grew without a source",
            "mechanical energy fell without a sink",
        ],
        "sim.dt_s",
    );
}
