//! The README's commands stay true: every example it (or a page of docs/) gives a user to
//! paste in a code block is one `brb` accepts, naming files that exist, and its test command
//! is the one CI runs.
//!
//! Each example is handed to bash (for its globs and quotes) with `--help` after it: clap
//! reads the arguments in order, so an unknown flag or a value of the wrong type is refused
//! before the help is printed, while nothing is run. Running them all would be a fit and a
//! bench study; the tests of each command run them.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The lines of a Markdown page's fenced blocks, a line continued with `\` joined to the next.
fn fenced_lines(text: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut inside = false;
    let mut pending = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            inside = !inside;
            continue;
        }
        if !inside {
            continue;
        }
        match line.trim_end().strip_suffix('\\') {
            Some(head) => pending.push_str(head),
            None => {
                pending.push_str(line);
                lines.push(std::mem::take(&mut pending).trim().to_string());
            }
        }
    }
    lines
}

/// A synopsis (`brb run SCENE... [--out DIR]`) rather than an example: it has a placeholder
/// in capitals, an option in brackets, an ellipsis or a choice.
fn is_synopsis(command: &str) -> bool {
    command.contains('[')
        || command.contains("...")
        || command.contains('|')
        || command.split_whitespace().any(|word| {
            let word = word.trim_start_matches('-');
            word.chars().any(|c| c.is_ascii_uppercase())
                && word
                    .chars()
                    .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || "_.=:/".contains(c))
        })
}

/// A page's examples of `brb` (and of `cargo run --release --`, as `brb`), their comments
/// cut. A line that reads a shell variable is a job script's (the Slurm pair), which
/// `.ci/slurm/run` submits as it stands; one with a redirection is left out with it, so that
/// no check writes a file.
fn examples(page: &str) -> Vec<String> {
    fenced_lines(page)
        .into_iter()
        .filter_map(|line| {
            let line = match line.strip_prefix("cargo run --release -- ") {
                Some(rest) => format!("brb {rest}"),
                None => line,
            };
            // The first command of a chain (`brb fit ... && cp ...`): only brb's own line
            // is checked, and nothing after it may run.
            let end = [" #", "&&", ";"]
                .iter()
                .filter_map(|cut| line.find(cut))
                .min()
                .unwrap_or(line.len());
            let command = line[..end].trim_end().to_string();
            let shell = ['$', '`', '>', '<'].iter().any(|c| command.contains(*c));
            (command.starts_with("brb ") && !is_synopsis(&command) && !shell).then_some(command)
        })
        .collect()
}

/// A folder with `brb` in it, for bash's PATH.
fn bin_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("brb-test-{}-readme-bin", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let link = dir.join("brb");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_brb"), &link).unwrap();
    dir
}

/// Runs `script` in bash, from the package root, with `bin` first on the PATH.
fn bash(script: &str, bin: &Path) -> std::process::Output {
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    Command::new("bash")
        .args(["-O", "extglob", "-c", script])
        .env("PATH", path)
        .output()
        .expect("bash runs")
}

#[test]
fn every_example_in_the_readme_and_the_docs_parses_and_names_files_that_exist() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let in_readme = examples(&readme);
    // The quick tour has a few examples for each command; a change to the reader that lost
    // them would pass with nothing checked.
    assert!(in_readme.len() >= 10, "{in_readme:#?}");
    assert!(
        in_readme.contains(&"brb compare scenes/flight-*.toml --mocap assets/mocap".to_string()),
        "the main job is an example: {in_readme:#?}"
    );
    // The docs' blocks too: what they give to paste is held to the same.
    let mut pasted = in_readme.clone();
    for entry in std::fs::read_dir("docs").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            pasted.extend(examples(&std::fs::read_to_string(&path).unwrap()));
        }
    }
    let bin = bin_dir();
    let mut wrong = Vec::new();
    for command in &pasted {
        let parsed = bash(&format!("{command} --help"), &bin);
        if !parsed.status.success() {
            let why = String::from_utf8_lossy(&parsed.stderr);
            wrong.push(format!(
                "{command}\n    {}",
                why.lines().next().unwrap_or("")
            ));
        }
        // The arguments as bash expands them; a path (not a flag, not an override, not what
        // the example writes under out/) must be there.
        let args = command.strip_prefix("brb ").unwrap();
        let listed = bash(
            &format!(
                "set -- {args}; for a; do case $a in -*|*=*|out|out/*) ;; \
                 */*) [ -e \"$a\" ] || echo \"$a\";; esac; done"
            ),
            &bin,
        );
        for missing in String::from_utf8_lossy(&listed.stdout).lines() {
            wrong.push(format!("{command}\n    no such file: {missing}"));
        }
    }
    let _ = std::fs::remove_dir_all(&bin);
    assert!(
        wrong.is_empty(),
        "examples in the README and docs/:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_readmes_test_command_is_the_one_ci_runs() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let ci = std::fs::read_to_string(".ci/run").unwrap();
    let lines = fenced_lines(&readme);
    let at = lines
        .iter()
        .position(|l| l.starts_with("# all tests"))
        .expect("the README's two commands name the test command");
    let command = &lines[at + 1];
    assert!(command.starts_with("cargo test"), "{command}");
    assert!(
        ci.lines().any(|l| l.trim() == command),
        "the README's `{command}` is not a line of .ci/run"
    );
}

#[test]
fn a_synopsis_and_a_chain_are_told_from_an_example() {
    for synopsis in [
        "brb run SCENE... [--out DIR]",
        "brb mocap FILE.csv|DIR...",
        "brb tunnel SCENE --speed U",
        "brb sweep SCENE --vary KEY=START:STOP:N",
    ] {
        assert!(is_synopsis(synopsis), "{synopsis}");
    }
    for example in [
        "brb compare scenes/flight-*.toml --mocap assets/mocap",
        "brb sweep scenes/bench-undulating.toml --vary abdomen.m2_g=0.5:2:8 --duration 1",
    ] {
        assert!(!is_synopsis(example), "{example}");
    }
    // Only brb's own command of a chain is checked, so the check never runs what follows it.
    let chained = "```sh\ncargo run --release -- fit a.toml \\\n    --out out/f && cp out/f/fit.toml b.toml\n```\n";
    assert_eq!(examples(chained), ["brb fit a.toml     --out out/f"]);
    assert!(examples("```sh\nbrb mocap assets/mocap > out/m.txt\n```\n").is_empty());
}
