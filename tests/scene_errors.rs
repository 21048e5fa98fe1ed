//! Bad scenes are refused with the file, the key and the reason.

mod common;

use std::path::{Path, PathBuf};

fn write_scene(name: &str, body: &str) -> PathBuf {
    // One folder per scene: the tests run in parallel.
    let dir = common::temp_dir(&format!("scene-test-{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let robot = std::fs::read_to_string("scenes/brb.toml").unwrap();
    std::fs::write(dir.join("brb.toml"), robot).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, format!("include = \"brb.toml\"\n{body}")).unwrap();
    path
}

fn error_of(name: &str, body: &str, sets: &[&str]) -> String {
    let path = write_scene(name, body);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let err = brb::scene::load(&path, &sets).expect_err("the scene must be refused");
    err.to_string()
}

#[test]
fn the_shipped_scenes_load() {
    for entry in std::fs::read_dir("scenes").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let loaded = brb::scene::load(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
            brb::scene::compile(&loaded).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}

#[test]
fn errors_name_file_key_and_reason() {
    let cases: &[(&str, &str, &[&str], &[&str])] = &[
        (
            "unknown.toml",
            "[abdomen]\nm2 = 2.0\n",
            &[],
            &["unknown.toml:3:1", "abdomen.m2", "did you mean `m2_g`"],
        ),
        (
            "wrong_type.toml",
            "[abdomen]\nm2_g = \"heavy\"\n",
            &[],
            &["wrong_type.toml", "abdomen.m2_g", "invalid type"],
        ),
        (
            "negative_mass.toml",
            "[abdomen]\nm2_g = -1.0\n",
            &[],
            &["negative_mass.toml:3:1", "abdomen.m2_g", "positive"],
        ),
        (
            "nan.toml",
            "[wing]\nl6_mm = nan\n",
            &[],
            &["nan.toml:3:1", "wing.l6_mm", "finite"],
        ),
        (
            "linkage.toml",
            "[thorax]\nl2_mm = 5.0\n",
            &[],
            &["linkage.toml:3:1", "thorax.l2_mm", "cannot be assembled"],
        ),
        (
            "rod.toml",
            "[crank]\nl4_mm = 8.0\n",
            &[],
            &["rod.toml:3:1", "crank.l4_mm", "longer than the crank"],
        ),
        (
            "dt.toml",
            "[sim]\ndt_s = 0.5\n",
            &[],
            &["dt.toml:3:1", "sim.dt_s", "not a usable step"],
        ),
        // An extreme value is shown in exponent form, not as three hundred digits.
        (
            "tiny_dt.toml",
            "[sim]\ndt_s = 1e-300\n",
            &[],
            &[
                "tiny_dt.toml:3:1",
                "sim.dt_s",
                "1e-300 s is not a usable step",
            ],
        ),
        (
            "tiny_step.toml",
            "[sim]\nmax_crank_step_deg = -2.5e-20\n",
            &[],
            &["sim.max_crank_step_deg", "must be positive, got -2.5e-20"],
        ),
        (
            "band.toml",
            "[band]\ntorque_curve = [[0.0, 0.0], [40.0, 0.02], [80.0, 0.01]]\n",
            &[],
            &["band.toml:3:1", "band.torque_curve", "must not fall"],
        ),
        (
            "config.toml",
            "[abdomen]\nconfig = \"wiggly\"\n",
            &[],
            &["config.toml", "abdomen.config", "unknown variant"],
        ),
        (
            "set.toml",
            "",
            &["abdomen.m2=1"],
            &["--set", "abdomen.m2", "did you mean `m2_g`"],
        ),
        (
            "settype.toml",
            "",
            &["abdomen.m2_g=heavy"],
            &["abdomen.m2_g", "invalid type"],
        ),
        // An integer too long for TOML is still a number: its range is what is wrong.
        (
            "setlong.toml",
            "",
            &["sim.dt_s=100000000000000000000000000"],
            &["--set", "sim.dt_s", "1e26 s is not a usable step"],
        ),
        (
            "syntax.toml",
            "[abdomen\n",
            &[],
            &["syntax.toml:2:", "TOML syntax error"],
        ),
    ];
    for (name, body, sets, needles) in cases {
        let msg = error_of(name, body, sets);
        for needle in *needles {
            assert!(
                msg.contains(needle),
                "{name}: `{msg}` should mention `{needle}`"
            );
        }
    }
}

#[test]
fn include_cycles_and_missing_includes_are_refused() {
    let dir = common::temp_dir("include-test");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("a.toml"), "include = \"b.toml\"\n").unwrap();
    std::fs::write(dir.join("b.toml"), "include = \"a.toml\"\n").unwrap();
    let msg = brb::scene::load(&dir.join("a.toml"), &[])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("include cycle"), "{msg}");
    std::fs::write(dir.join("c.toml"), "include = \"nowhere.toml\"\n").unwrap();
    let msg = brb::scene::load(&dir.join("c.toml"), &[])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("c.toml:1:1") && msg.contains("does not exist"),
        "{msg}"
    );
    assert!(brb::scene::load(Path::new("scenes/none-such.toml"), &[]).is_err());
}

/// `include = [..]` stacks layers in order: a later one overrides an earlier one, the file
/// itself overrides them all, and an error names the layer the key was written in.
#[test]
fn listed_includes_merge_in_order() {
    let dir = common::temp_dir("include-list");
    std::fs::create_dir_all(&dir).unwrap();
    let robot = std::fs::read_to_string("scenes/brb.toml").unwrap();
    std::fs::write(dir.join("brb.toml"), robot).unwrap();
    std::fs::write(dir.join("a.toml"), "[abdomen]\nm2_g = 2.0\nd5_mm = 150.0\n").unwrap();
    std::fs::write(dir.join("b.toml"), "[abdomen]\nm2_g = 3.0\n").unwrap();
    let scene = |body: &str| {
        std::fs::write(dir.join("s.toml"), body).unwrap();
        brb::scene::load(&dir.join("s.toml"), &[])
    };
    let both = scene("include = [\"brb.toml\", \"a.toml\", \"b.toml\"]\n").unwrap();
    assert_eq!(
        both.number("abdomen.m2_g"),
        Some(3.0),
        "the last layer wins"
    );
    assert_eq!(
        both.number("abdomen.d5_mm"),
        Some(150.0),
        "an earlier layer's other keys stay"
    );
    let own = scene("include = [\"brb.toml\", \"b.toml\"]\n[abdomen]\nm2_g = 4.0\n").unwrap();
    assert_eq!(
        own.number("abdomen.m2_g"),
        Some(4.0),
        "the file itself wins"
    );
    std::fs::write(dir.join("b.toml"), "[abdomen]\nm2_g = -3.0\n").unwrap();
    let msg = scene("include = [\"brb.toml\", \"b.toml\"]\n")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("b.toml:2:1") && msg.contains("abdomen.m2_g"),
        "{msg}"
    );
}

/// The binary: bad input exits 2, says why on stderr, and leaves nothing under --out.
#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let out = common::temp_dir("out-test");
    let _ = std::fs::remove_dir_all(&out);
    let bad = write_scene("cli_bad.toml", "[sim]\ndt_s = -1e-5\n");
    for args in [
        vec!["check".to_string(), bad.display().to_string()],
        vec![
            "run".into(),
            "scenes/bench-none.toml".into(),
            bad.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ],
        vec![
            "run".into(),
            "scenes/bench-none.toml".into(),
            "--set".into(),
            "sim.dt_s=nan".into(),
            "--out".into(),
            out.display().to_string(),
        ],
    ] {
        let o = common::brb_command().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains("sim.dt_s"), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

/// A key the scene files leave at its default is still a key: `--set` reaches it, and a
/// misspelt one beside it is still refused.
#[test]
fn a_key_left_at_its_default_can_be_set() {
    let path = Path::new("scenes/bench-fixed.toml");
    let plain = brb::scene::load(path, &[]).unwrap();
    assert_eq!(plain.scene.aero.wind_m_s, [0.0; 3]);
    let set = brb::scene::load(path, &["aero.wind_m_s=[-2.6, 0.0, 0.5]".to_string()]).unwrap();
    assert_eq!(set.scene.aero.wind_m_s, [-2.6, 0.0, 0.5]);
    let err = brb::scene::load(path, &["aero.wind_ms=[1.0, 0.0, 0.0]".to_string()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("aero.wind_ms") && err.contains("no such key") && err.contains("wind_m_s"),
        "{err}"
    );
}
