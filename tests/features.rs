//! One compile for the binary, the tests and the wheel: every crate the binary compiles is
//! compiled with the same features when the tests (with the dev-dependencies) and the Python
//! package (with pyo3) are built, so that `cargo build --release`, `cargo test --release` and
//! `pip install ./python` share its artifacts. A crate whose features differ is compiled again,
//! with every crate above it (arrow and wgpu among them). Read from `cargo tree`, which resolves
//! features as the builds do (resolver 2, host and target dependencies apart).

use std::collections::{BTreeMap, BTreeSet};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Each crate of one build (name, version, and whether it is a proc macro) with its features.
fn features(args: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
    let mut child = Command::new(env!("CARGO"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["tree", "--locked", "--prefix", "none", "-f", "{p} {f}"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cargo runs");
    // `cargo tree` resolves from the lock file; on a fresh machine it downloads the manifests of
    // the crates no build has fetched yet (pyo3's before the wheel is built) from the registry.
    let start = Instant::now();
    while child.try_wait().expect("cargo tree").is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("cargo tree {args:?} ran past 120 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().expect("cargo tree's output");
    assert!(
        out.status.success(),
        "cargo tree {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut crates: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        // `name vX.Y.Z [(source)] [(proc-macro)] feat,feat`; lines ending `(*)` repeat a crate.
        let words: Vec<&str> = line.split_whitespace().collect();
        if words.len() < 2 || line.ends_with("(*)") {
            continue;
        }
        let mut key = format!("{} {}", words[0], words[1]);
        if line.contains("(proc-macro)") {
            key.push_str(" (proc-macro)");
        }
        let last = words[words.len() - 1];
        let feats = crates.entry(key).or_default();
        if words.len() > 2 && !last.starts_with('(') {
            feats.extend(last.split(',').map(str::to_string));
        }
    }
    crates
}

#[test]
fn the_tests_and_the_wheel_compile_the_binarys_crates_with_the_binarys_features() {
    let binary = features(&["-p", "hydrogas", "-e", "normal,build"]);
    let tests = features(&["-p", "hydrogas", "-e", "normal,build,dev"]);
    let wheel = features(&["-p", "hydrogas-python", "-e", "normal,build"]);
    assert!(
        binary.len() > 100,
        "expected the binary's dependency tree, got {} crates",
        binary.len()
    );
    let mut differ = Vec::new();
    for (krate, own) in &binary {
        for (build, theirs) in [("the tests", &tests), ("the wheel", &wheel)] {
            let Some(f) = theirs.get(krate) else { continue };
            if f != own {
                differ.push(format!(
                    "{krate}: built for {build} with {:?} more and {:?} fewer features than for the binary",
                    f.difference(own).collect::<Vec<_>>(),
                    own.difference(f).collect::<Vec<_>>()
                ));
            }
        }
    }
    assert!(
        differ.is_empty(),
        "crates compiled twice (turn the features on for the binary too, in Cargo.toml):\n{}",
        differ.join("\n")
    );
}
