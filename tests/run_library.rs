//! The run driver as a library ([`hydrogas::run::run_study`]), without the command line: the
//! result file it writes is the one `hydrogas run` writes for the same study, byte for byte.

mod common;

use common::{run_cpu, study};
use hydrogas::engine::Precision;
use hydrogas::output::file::Format;
use hydrogas::run::{run_log_path, run_study, Backend, Observer, Progress, RunOptions, Sink};
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use std::path::Path;
use std::sync::Mutex;

/// Keeps the last progress report and prints nothing.
#[derive(Default)]
struct LastProgress(Mutex<Option<Progress>>);

impl Observer for LastProgress {
    fn progress(&self, progress: &Progress) {
        *self.0.lock().unwrap() = Some(*progress);
    }
}

#[test]
fn run_study_writes_the_file_hydrogas_run_writes() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("passive_vs_semiactive.toml");
    let cli = dir.path().join("cli.arrow");
    run_cpu(&s, cli.to_str().unwrap(), &[]);

    let plan = Plan::new(Study::load(Path::new(&s)).unwrap()).unwrap();
    let options = RunOptions {
        backend: Backend::Cpu,
        precision: Precision::F32,
        threads: None,
        batch_runs: None,
        format: Format::Arrow,
        progress_every_s: 0.0,
        quiet: true,
    };
    let lib = dir.path().join("lib.arrow");
    let observer = LastProgress::default();
    let summary = run_study(&plan, &options, &Sink::File(lib.clone()), &observer).unwrap();

    assert_eq!(
        std::fs::read(&lib).unwrap(),
        std::fs::read(&cli).unwrap(),
        "the library's file and the command line's"
    );
    assert!(summary.stopped.is_none());
    assert_eq!(
        (summary.counts.runs, summary.counts.files),
        (plan.runs(), 1)
    );
    assert_eq!(summary.runs_to_do, plan.runs());
    assert_eq!(summary.adapter, "cpu");
    let last = observer.0.lock().unwrap().expect("progress was reported");
    assert_eq!((last.done, last.total), (plan.runs(), plan.runs()));
    assert!(run_log_path(&lib).is_file(), "the run log beside the file");
}
