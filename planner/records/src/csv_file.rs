//! Writing a record file row by row (each row flushed, so a crash loses nothing written) and
//! reading it back, with the header taken from the row type's fields: the type is the format.

use serde::Serialize;
use serde::de::{self, DeserializeOwned, Visitor};
use std::fs::File;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A record file that cannot be written or read.
#[derive(Debug, Error)]
pub enum RecordError {
    /// Missing, unreadable or unwritable.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A row that does not parse.
    #[error("{}:{line}: {message}", path.display())]
    Row {
        /// The file.
        path: PathBuf,
        /// Line, from 1.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

/// The field names of the struct `T`, in order: what its CSV header is. Read off serde's own
/// description of the struct, so the header cannot drift from the type.
pub fn columns<T: DeserializeOwned>() -> &'static [&'static str] {
    struct Names(Option<&'static [&'static str]>);
    #[derive(Debug)]
    struct Stop;
    impl std::fmt::Display for Stop {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("field names read")
        }
    }
    impl std::error::Error for Stop {}
    impl de::Error for Stop {
        fn custom<M: std::fmt::Display>(_: M) -> Self {
            Stop
        }
    }
    impl<'de> de::Deserializer<'de> for &mut Names {
        type Error = Stop;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Stop> {
            self.0 = Some(fields);
            Err(Stop)
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let mut names = Names(None);
    let _ = T::deserialize(&mut names);
    names.0.expect("a record row is a struct with named fields")
}

/// A record file open for writing, one row of `T` at a time.
pub struct CsvWriter<T> {
    path: PathBuf,
    w: csv::Writer<File>,
    rows: u64,
    _row: PhantomData<T>,
}

fn io(path: &Path, e: csv::Error) -> RecordError {
    let source = match e.into_kind() {
        csv::ErrorKind::Io(e) => e,
        other => std::io::Error::other(format!("{other:?}")),
    };
    RecordError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl<T: Serialize + DeserializeOwned> CsvWriter<T> {
    /// Creates the file with its header (written and flushed at once: an empty run still says
    /// what its columns are).
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file);
        w.write_record(columns::<T>()).map_err(|e| io(path, e))?;
        w.flush().map_err(|source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(CsvWriter {
            path: path.to_path_buf(),
            w,
            rows: 0,
            _row: PhantomData,
        })
    }

    /// Goes on with the record file at `path`, written by an earlier session of the run: its
    /// header must be this file's, and a row torn by a power cut after the last line end is cut
    /// off first (it was never a row; appending after it would glue the next row to it).
    /// Returns the writer and the bytes cut.
    pub fn append(path: &Path) -> Result<(Self, u64), RecordError> {
        let bytes = read_file(path)?;
        let whole = whole_len(&bytes);
        let header = columns::<T>().join(",");
        let first = bytes.split(|&b| b == b'\n').next().unwrap_or_default();
        if whole == 0 || first != header.as_bytes() {
            return Err(RecordError::Row {
                path: path.to_path_buf(),
                line: 1,
                message: format!("not this record file's header (expected {header:?})"),
            });
        }
        let open = || -> std::io::Result<File> {
            use std::io::Seek;
            let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
            f.set_len(whole as u64)?;
            f.sync_all()?;
            f.seek(std::io::SeekFrom::End(0))?;
            Ok(f)
        };
        let file = open().map_err(|source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file);
        Ok((
            CsvWriter {
                path: path.to_path_buf(),
                w,
                rows: rows_in(&bytes[..whole]),
                _row: PhantomData,
            },
            (bytes.len() - whole) as u64,
        ))
    }

    /// Appends a row and flushes it.
    pub fn row(&mut self, row: &T) -> Result<(), RecordError> {
        self.w.serialize(row).map_err(|e| io(&self.path, e))?;
        self.w.flush().map_err(|source| RecordError::Io {
            path: self.path.clone(),
            source,
        })?;
        self.rows += 1;
        Ok(())
    }

    /// Rows written (the header not counted).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Waits until every row written is on the disk (the journal records a point of the run
    /// only once the rows it counts are).
    pub fn sync(&mut self) -> Result<(), RecordError> {
        self.w
            .flush()
            .and_then(|()| self.w.get_ref().sync_data())
            .map_err(|source| RecordError::Io {
                path: self.path.clone(),
                source,
            })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

fn read_file(path: &Path) -> Result<Vec<u8>, RecordError> {
    std::fs::read(path).map_err(|source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Bytes of the whole lines: every row is written whole with its line end, so what follows the
/// last one is a row torn by a power cut.
fn whole_len(bytes: &[u8]) -> usize {
    bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1)
}

/// Rows in whole lines, the header not counted.
fn rows_in(whole: &[u8]) -> u64 {
    (whole.iter().filter(|&&b| b == b'\n').count() as u64).saturating_sub(1)
}

/// Whole rows of the record file at `path`, the header and a torn last row not counted.
pub fn whole_rows(path: &Path) -> Result<u64, RecordError> {
    let bytes = read_file(path)?;
    Ok(rows_in(&bytes[..whole_len(&bytes)]))
}

/// Every row of the record file at `path`, with its line number; an error names the file, the
/// line and the column. Every row is written whole with its line end, so bytes after the last
/// line end are a row torn by a power cut: dropped, never misread (a cut number would still
/// parse).
pub fn read_rows<T: DeserializeOwned>(path: &Path) -> Result<Vec<(u64, T)>, RecordError> {
    let bytes = read_file(path)?;
    let whole = whole_len(&bytes);
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(&bytes[..whole]);
    let row_error = |line: u64, e: csv::Error| -> RecordError {
        let line = e.position().map_or(line, |p| p.line());
        let message = match e.into_kind() {
            csv::ErrorKind::Deserialize { err, .. } => match err.field() {
                Some(i) => format!(
                    "column {}: {}",
                    columns::<T>().get(i as usize).unwrap_or(&"?"),
                    err.kind()
                ),
                None => err.kind().to_string(),
            },
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => format!("{len} columns, expected {expected_len}"),
            csv::ErrorKind::Io(source) => {
                return RecordError::Io {
                    path: path.to_path_buf(),
                    source,
                };
            }
            other => format!("{other:?}"),
        };
        RecordError::Row {
            path: path.to_path_buf(),
            line,
            message,
        }
    };
    let headers = r.headers().map_err(|e| row_error(1, e))?.clone();
    let mut out = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        match r.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(row_error(0, e)),
        }
        let line = record.position().map_or(0, |p| p.line());
        let row = record
            .deserialize::<T>(Some(&headers))
            .map_err(|e| row_error(line, e))?;
        out.push((line, row));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Row {
        time_s: f64,
        x_mm: f64,
    }

    #[test]
    fn a_row_torn_by_a_power_cut_is_dropped_not_misread() {
        let dir = std::env::temp_dir().join(format!("records-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("rows.csv");
        let mut w = CsvWriter::<Row>::create(&p).unwrap();
        for i in 0..3 {
            w.row(&Row {
                time_s: i as f64,
                x_mm: 1234.5,
            })
            .unwrap();
        }
        assert_eq!(w.rows(), 3);
        w.sync().unwrap();
        drop(w);
        // The fourth row cut inside its number: "12" of "1234.5" would parse.
        let mut bytes = std::fs::read(&p).unwrap();
        bytes.extend_from_slice(b"3.0,12");
        std::fs::write(&p, &bytes).unwrap();
        let rows = read_rows::<Row>(&p).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(rows.len(), 3);
        assert!(rows.iter().all(|(_, r)| r.x_mm == 1234.5));
    }

    #[test]
    fn appending_goes_on_after_the_last_whole_row_and_refuses_another_file() {
        let dir = std::env::temp_dir().join(format!("records-append-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("rows.csv");
        let mut w = CsvWriter::<Row>::create(&p).unwrap();
        for i in 0..2 {
            w.row(&Row {
                time_s: i as f64,
                x_mm: 1.5,
            })
            .unwrap();
        }
        drop(w);
        let mut bytes = std::fs::read(&p).unwrap();
        bytes.extend_from_slice(b"2.0,1");
        std::fs::write(&p, &bytes).unwrap();
        let (mut w, cut) = CsvWriter::<Row>::append(&p).unwrap();
        assert_eq!((w.rows(), cut), (2, 5));
        w.row(&Row {
            time_s: 2.0,
            x_mm: 7.25,
        })
        .unwrap();
        drop(w);
        let rows = read_rows::<Row>(&p).unwrap();
        assert_eq!(rows.len(), 3);
        assert_eq!((rows[2].0, rows[2].1.x_mm), (4, 7.25));
        // Another record file's header: not appended to.
        std::fs::write(&p, "time_s,y_mm\n1,2\n").unwrap();
        let e = CsvWriter::<Row>::append(&p).err().unwrap().to_string();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(e.contains("not this record file's header"), "{e}");
    }
}
