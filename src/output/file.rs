//! Result files on disk, as Arrow IPC (Feather v2) or Parquet: written under a hidden temporary
//! name (`.NAME.partial`, which readers of a dataset directory skip) and renamed when whole, so a
//! file that looks complete is complete; read back for a projection of their columns.

use crate::error::{Error, Result};
use crate::output::target::{Partial, Target};
use crate::study::limits::ROWS_PER_RECORD_BATCH;
use arrow::datatypes::Schema;
use arrow::ipc::writer::FileWriter;
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::{ArrowWriter, ProjectionMask};
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use parquet::format::KeyValue;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::Arc;

/// Rows per Parquet row group: four record batches.
pub const ROWS_PER_ROW_GROUP: u64 = 4 * ROWS_PER_RECORD_BATCH;

/// How result rows are stored.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Arrow IPC file (Feather v2): pyarrow, polars, DuckDB's arrow extension.
    #[default]
    Arrow,
    /// Parquet, Snappy-compressed, in row groups of 65 536 rows: DuckDB, Spark, polars.
    Parquet,
}

impl Format {
    /// The file name extension of the format.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Arrow => "arrow",
            Format::Parquet => "parquet",
        }
    }

    /// The format a file name names: `.parquet`, or `.arrow` / `.feather` / `.ipc`; `None` for
    /// any other name.
    pub fn named(path: &Path) -> Option<Format> {
        let e = path.extension()?.to_str()?.to_ascii_lowercase();
        match e.as_str() {
            "parquet" => Some(Format::Parquet),
            "arrow" | "feather" | "ipc" => Some(Format::Arrow),
            _ => None,
        }
    }

    /// The format a file name asks for: Parquet for `.parquet`, Arrow IPC for any other name.
    pub fn of_path(path: &Path) -> Format {
        Format::named(path).unwrap_or(Format::Arrow)
    }
}

enum Writer {
    Arrow(Box<FileWriter<BufWriter<File>>>),
    Parquet(Box<ArrowWriter<BufWriter<File>>>),
}

/// A result file being written to its [`Target`] under a hidden `.NAME.partial`, moved to its
/// name by [`finish`](Self::finish). Dropped unfinished (an error, an interrupted run), or
/// failing to finish, it removes its temporary file.
pub struct ResultFile {
    partial: Partial,
    writer: Option<Writer>,
}

impl ResultFile {
    /// A file in the format its name asks for ([`Format::of_path`]).
    pub fn create(target: &Target, schema: &Arc<Schema>) -> Result<ResultFile> {
        ResultFile::create_as(target, schema, Format::of_path(target.path()))
    }

    /// Creates the temporary file now, so an unwritable location fails before any simulation.
    pub fn create_as(target: &Target, schema: &Arc<Schema>, format: Format) -> Result<ResultFile> {
        let path = target.path();
        let (partial, file) = Partial::create(target).map_err(|e| {
            if e.kind() == std::io::ErrorKind::ResourceBusy {
                Error::Run(format!("{}: {e}", path.display()))
            } else {
                Error::input(
                    path,
                    format!(
                        "cannot write the output file (argument `-o`): {e}; expected a writable path"
                    ),
                )
            }
        })?;
        let fail = |e: String| Error::Run(format!("{}: {e}", path.display()));
        let out = BufWriter::new(file);
        let writer = match format {
            Format::Arrow => Writer::Arrow(Box::new(
                FileWriter::try_new(out, schema).map_err(|e| fail(e.to_string()))?,
            )),
            Format::Parquet => {
                // The schema's metadata (study, parameters, engine) also as Parquet key-value
                // metadata, for readers that do not decode the embedded Arrow schema.
                let mut metadata: Vec<KeyValue> = schema
                    .metadata()
                    .iter()
                    .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                    .collect();
                metadata.sort_by(|a, b| a.key.cmp(&b.key));
                let props = WriterProperties::builder()
                    .set_compression(Compression::SNAPPY)
                    .set_max_row_group_size(ROWS_PER_ROW_GROUP as usize)
                    .set_key_value_metadata(Some(metadata))
                    .build();
                Writer::Parquet(Box::new(
                    ArrowWriter::try_new(out, schema.clone(), Some(props))
                        .map_err(|e| fail(e.to_string()))?,
                ))
            }
        };
        Ok(ResultFile {
            partial,
            writer: Some(writer),
        })
    }

    pub fn write(&mut self, batch: &RecordBatch) -> Result<()> {
        let fail = |e: String| {
            Error::Run(format!(
                "{}: writing results: {e}",
                self.partial.name().display()
            ))
        };
        match self.writer.as_mut() {
            Some(Writer::Arrow(w)) => w.write(batch).map_err(|e| fail(e.to_string())),
            Some(Writer::Parquet(w)) => w.write(batch).map_err(|e| fail(e.to_string())),
            None => Err(fail("the file is already finished".into())),
        }
    }

    /// Closes the file, syncs it to disk and moves it to its final name; on any failure the
    /// temporary is removed.
    pub fn finish(mut self) -> Result<()> {
        let name = self.partial.name().display().to_string();
        let fail = |e: String| Error::Run(format!("{name}: finishing results: {e}"));
        let out = match self.writer.take() {
            Some(Writer::Arrow(mut w)) => {
                w.finish().map_err(|e| fail(e.to_string()))?;
                w.into_inner().map_err(|e| fail(e.to_string()))?
            }
            Some(Writer::Parquet(w)) => w.into_inner().map_err(|e| fail(e.to_string()))?,
            None => return Err(fail("the file is already finished".into())),
        };
        let file = out.into_inner().map_err(|e| fail(e.to_string()))?;
        self.partial.commit(file).map_err(|e| fail(e.to_string()))
    }
}

/// The columns of one result file that `keep` selects, with the file's schema projected to
/// them; the format is told by the name ([`Format::of_path`]).
pub fn read_file(
    path: &Path,
    keep: impl Fn(&str) -> bool,
) -> Result<(Arc<Schema>, Vec<RecordBatch>)> {
    let file = File::open(path).map_err(|e| Error::input(path, format!("cannot read: {e}")))?;
    let bad = |e: String| Error::input(path, e);
    match Format::of_path(path) {
        Format::Arrow => {
            let not_ipc = |e: arrow::error::ArrowError| bad(format!("not an Arrow IPC file: {e}"));
            let full = arrow::ipc::reader::FileReader::try_new(&file, None)
                .map_err(not_ipc)?
                .schema();
            let projection: Vec<usize> = (0..full.fields().len())
                .filter(|&i| keep(full.field(i).name()))
                .collect();
            let schema = Arc::new(full.project(&projection).map_err(|e| bad(e.to_string()))?);
            let reader = arrow::ipc::reader::FileReader::try_new(&file, Some(projection))
                .map_err(not_ipc)?;
            let batches = reader
                .collect::<std::result::Result<Vec<_>, _>>()
                .map_err(|e| bad(e.to_string()))?;
            Ok((schema, batches))
        }
        Format::Parquet => {
            let not_parquet =
                |e: parquet::errors::ParquetError| bad(format!("not a Parquet file: {e}"));
            let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(not_parquet)?;
            let full = builder.schema().clone();
            let projection: Vec<usize> = (0..full.fields().len())
                .filter(|&i| keep(full.field(i).name()))
                .collect();
            let schema = Arc::new(full.project(&projection).map_err(|e| bad(e.to_string()))?);
            let mask = ProjectionMask::roots(builder.parquet_schema(), projection);
            let reader = builder
                .with_projection(mask)
                .with_batch_size(ROWS_PER_RECORD_BATCH as usize)
                .build()
                .map_err(not_parquet)?;
            let batches = reader
                .collect::<std::result::Result<Vec<_>, _>>()
                .map_err(|e| bad(e.to_string()))?;
            Ok((schema, batches))
        }
    }
}

/// Every record batch of a result file, all columns (tests and analysis).
pub fn read_batches(path: &Path) -> Result<Vec<RecordBatch>> {
    read_file(path, |_| true).map(|(_, b)| b)
}
