//! The GPU engine's pipeline cache: results do not depend on it, and a damaged, foreign or
//! linked cache file, or a cache switched off, changes nothing but the compile time. Every test
//! points HYDROGAS_PIPELINE_CACHE_DIR at a temporary directory, never the user's cache. Needs a
//! GPU adapter (lavapipe is one): without one these tests skip, unless HYDROGAS_REQUIRE_GPU=1.

mod common;

use hydrogas::engine::cpu::Prepared;
use hydrogas::engine::gpu::{CacheUse, GpuEngine, Startup, PIPELINE_CACHE_DIR_ENV};
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The cache directory is read from the environment when an engine opens: one test at a time.
static ENV: Mutex<()> = Mutex::new(());

/// An engine opened with the cache directory `dir` (None: the variable set to `off`).
fn engine(dir: Option<&Path>) -> Option<GpuEngine> {
    match dir {
        Some(d) => std::env::set_var(PIPELINE_CACHE_DIR_ENV, d),
        None => std::env::set_var(PIPELINE_CACHE_DIR_ENV, "off"),
    }
    common::gpu_engine()
}

/// Six short quarter-car runs (one pipeline, quick to compile).
fn plan() -> Plan {
    let text = r#"[study]
name = "startup"
seed = 1
[simulation]
dt_s = 0.0005
duration_s = 0.25
[control]
law = "skyhook-on-off"
actuator = "ideal"
[terrain]
kind = "sine"
wavelength_m = 4.0
amplitude_m = 0.15
waves = 2
lead_in_m = 0.0
lead_out_m = 5.0
[sweep]
"control.csky_ns_per_m" = { from = 0, to = 30000, steps = 3 }
speed_kmh = [20, 40]
"#;
    Plan::new(Study::parse(Path::new("startup.toml"), text.to_string()).unwrap()).unwrap()
}

/// The plan's results on `gpu`, as text that holds every bit of every number, and its start-up.
fn results(gpu: &GpuEngine) -> (String, Startup) {
    let plan = plan();
    let prepared = Prepared::<f32>::new(&plan);
    let r = gpu.run_range(&plan, &prepared, 0..plan.runs()).unwrap();
    assert_eq!(r.len() as u64, plan.runs());
    (format!("{r:?}"), gpu.startup())
}

/// The results with no cache at all.
fn reference() -> Option<String> {
    let gpu = engine(None)?;
    let (r, s) = results(&gpu);
    assert_eq!(s.cache, CacheUse::Off);
    Some(r)
}

/// The cache files in `dir`.
fn cache_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    files.sort();
    files
}

/// Whether this adapter keeps a cache; says so when it does not.
fn supported(s: &Startup) -> bool {
    if s.cache == CacheUse::Unsupported {
        eprintln!("the adapter has no PIPELINE_CACHE: only the results are compared");
        return false;
    }
    true
}

/// A first engine writes the cache file; a second reads it and gives the same bytes as an
/// engine without a cache.
#[test]
fn a_second_engine_with_the_cache_gives_identical_results() {
    let _env = ENV.lock().unwrap_or_else(|e| e.into_inner());
    let Some(reference) = reference() else { return };
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("nested").join("hydrogas");
    let (first, s1) = results(&engine(Some(&cache)).unwrap());
    assert_eq!(first, reference);
    if !supported(&s1) {
        return;
    }
    assert_eq!(s1.cache, CacheUse::Dir(cache.clone()));
    assert_eq!((s1.cache_hits, s1.cache_misses), (0, 1), "{s1:?}");
    assert!(s1.warnings.is_empty(), "{:?}", s1.warnings);
    let files = cache_files(&cache);
    assert_eq!(files.len(), 1, "{files:?}");
    let (second, s2) = results(&engine(Some(&cache)).unwrap());
    assert_eq!(second, reference);
    assert_eq!((s2.cache_hits, s2.cache_misses), (1, 0), "{s2:?}");
    assert!(s2.warnings.is_empty(), "{:?}", s2.warnings);
    assert_eq!(s2.compiles.len(), 1);
    assert!(s2.first_dispatch_s.is_some());
    assert!(
        s2.summary().starts_with("gpu start-up "),
        "{}",
        s2.summary()
    );
    // No temporary file is left behind.
    assert_eq!(cache_files(&cache), files);
}

/// A damaged file (garbage, a flipped byte, a cut), a foreign one (another key) and one whose
/// checksum holds but whose data wgpu does not know are all ignored; the run is unchanged.
#[test]
fn a_corrupt_or_foreign_cache_file_is_ignored() {
    let _env = ENV.lock().unwrap_or_else(|e| e.into_inner());
    let Some(reference) = reference() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (_, s) = results(&engine(Some(dir.path())).unwrap());
    if !supported(&s) {
        return;
    }
    let file = cache_files(dir.path()).pop().unwrap();
    let good = std::fs::read(&file).unwrap();
    let mut flipped = good.clone();
    *flipped.last_mut().unwrap() ^= 0x40;
    let mut foreign = good.clone();
    foreign[8] ^= 1;
    // Our header and checksum over data that is not wgpu's.
    let junk = b"not a wgpu pipeline cache at all".repeat(4);
    let mut unknown = good[..40].to_vec();
    unknown.extend_from_slice(&(junk.len() as u64).to_le_bytes());
    unknown.extend_from_slice(&Sha256::digest(&junk));
    unknown.extend_from_slice(&junk);
    let cases: [(&str, Vec<u8>, bool); 6] = [
        ("garbage", b"\x00\xffgarbage".repeat(50), true),
        ("empty", Vec::new(), true),
        ("flipped", flipped, true),
        ("cut", good[..good.len() - 1].to_vec(), true),
        ("foreign", foreign, false),
        ("unknown data", unknown, false),
    ];
    for (name, bytes, warned) in cases {
        std::fs::write(&file, &bytes).unwrap();
        let (r, s) = results(&engine(Some(dir.path())).unwrap());
        assert_eq!(r, reference, "{name}");
        assert_eq!(!s.warnings.is_empty(), warned, "{name}: {:?}", s.warnings);
        if name != "unknown data" {
            assert_eq!((s.cache_hits, s.cache_misses), (0, 1), "{name}: {s:?}");
        }
        // The bad file was replaced by a good one.
        let (r, s) = results(&engine(Some(dir.path())).unwrap());
        assert_eq!(r, reference, "{name}, rewritten");
        assert_eq!(s.cache_hits, 1, "{name}, rewritten: {s:?}");
    }
}

/// A symbolic link where the cache file goes is neither followed (read) nor replaced (written),
/// whether it points at a good cache file, at another file, or nowhere.
#[cfg(unix)]
#[test]
fn a_symlink_at_the_cache_path_is_neither_followed_nor_replaced() {
    let _env = ENV.lock().unwrap_or_else(|e| e.into_inner());
    let Some(reference) = reference() else { return };
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let (_, s) = results(&engine(Some(&cache)).unwrap());
    if !supported(&s) {
        return;
    }
    let file = cache_files(&cache).pop().unwrap();
    let good = std::fs::read(&file).unwrap();
    let elsewhere = dir.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    let copy = elsewhere.join("good-copy");
    std::fs::write(&copy, &good).unwrap();
    let other = elsewhere.join("precious");
    std::fs::write(&other, b"not yours").unwrap();
    let missing = elsewhere.join("missing");
    for target in [&copy, &other, &missing] {
        std::fs::remove_file(&file).unwrap();
        std::os::unix::fs::symlink(target, &file).unwrap();
        let (r, s) = results(&engine(Some(&cache)).unwrap());
        assert_eq!(r, reference, "{}", target.display());
        assert_eq!(s.cache_hits, 0, "followed {}: {s:?}", target.display());
        assert!(!s.warnings.is_empty(), "{}", target.display());
        let meta = std::fs::symlink_metadata(&file).unwrap();
        assert!(meta.file_type().is_symlink(), "{}", target.display());
        assert_eq!(&std::fs::read_link(&file).unwrap(), target);
    }
    assert_eq!(std::fs::read(&copy).unwrap(), good);
    assert_eq!(std::fs::read(&other).unwrap(), b"not yours");
    assert!(!missing.exists());
    // Nothing but the link in the cache directory (no temporary files).
    assert_eq!(cache_files(&cache), vec![file]);
}

/// `off` or an empty value switches the cache off: no file is read or written.
#[test]
fn the_cache_can_be_switched_off() {
    let _env = ENV.lock().unwrap_or_else(|e| e.into_inner());
    let Some(reference) = reference() else { return };
    let dir = tempfile::tempdir().unwrap();
    // A good cache file for the directory, to show that it is not read.
    let (_, s) = results(&engine(Some(dir.path())).unwrap());
    let before = cache_files(dir.path());
    for value in ["off", ""] {
        std::env::set_var(PIPELINE_CACHE_DIR_ENV, value);
        let gpu = GpuEngine::new(true).unwrap();
        let (r, s) = results(&gpu);
        assert_eq!(r, reference, "{value:?}");
        assert_eq!(s.cache, CacheUse::Off, "{value:?}");
        assert_eq!((s.cache_hits, s.cache_misses), (0, 0), "{value:?}");
        assert!(s.summary().contains("cache off"), "{}", s.summary());
    }
    assert_eq!(hydrogas::engine::gpu::pipeline_cache_dir(), None);
    if supported(&s) {
        assert_eq!(cache_files(dir.path()), before);
    }
}
