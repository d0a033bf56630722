//! The mission journal (`journal.log`): append-only, one line per completed unit of work (a leg
//! started or ended, a gauge taken, a scan segment closed, an indication, follow-up legs queued,
//! the stop), each line checksummed and synced to the disk before the run goes on. A power cut
//! leaves every line written before it readable; a torn last line is detected and dropped,
//! never misread. A line that fails its checksum anywhere else is damage, and reading says so.
//!
//! A line is `CRC32 JSON` (the checksum in eight hex digits over the JSON's bytes). Entries are
//! numbered from 1 across the whole run, sessions included, so a journal from another run or a
//! gap shows.

use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The journal's format, in its first entry.
pub const JOURNAL_FORMAT: &str = "planner-journal/1";

/// A journal that cannot be written or read.
#[derive(Debug, Error)]
pub enum JournalError {
    /// Missing, unreadable or unwritable.
    #[error("{}: {source}", path.display())]
    Io {
        /// The journal.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A line before the last that fails its checksum or does not parse: the file was damaged
    /// after it was written, and nothing after it can be trusted to be what the run wrote.
    #[error("{}:{line}: {message}", path.display())]
    Damaged {
        /// The journal.
        path: PathBuf,
        /// Line, from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl From<JournalError> for std::io::Error {
    /// The error as an I/O error that still names the journal (what the run's other record
    /// errors become).
    fn from(e: JournalError) -> Self {
        match e {
            JournalError::Io { path, source } => {
                std::io::Error::new(source.kind(), format!("{}: {source}", path.display()))
            }
            other => std::io::Error::other(other.to_string()),
        }
    }
}

/// One record of the journal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum Event {
    /// A session of the run began (the first, or a resumption).
    Session {
        /// [`JOURNAL_FORMAT`].
        format: String,
        /// 1 for the first run, then one more per resumption.
        session: u32,
        /// SHA-256 of `mission.yaml` as run, hex.
        mission_sha256: String,
        /// SHA-256 of `plan.json`, hex.
        plan_sha256: String,
        /// When it began, UTC (ISO 8601).
        started_utc: String,
        /// The session's Foxglove recording, if any (a new file per session).
        recording: Option<String>,
    },
    /// A leg began.
    LegStarted {
        /// Mission time, s.
        time_s: f64,
        /// The leg's number.
        leg: usize,
        /// Scan, transit, follow-up.
        kind: String,
        /// The line it scans, if any.
        line: Option<usize>,
    },
    /// A leg ended where it was meant to: the crawler's estimated pose then.
    LegEnded {
        /// Mission time, s.
        time_s: f64,
        /// The leg's number.
        leg: usize,
        /// The line it scanned, if any.
        line: Option<usize>,
        /// Estimated pose on the plate, mm and degrees.
        x_mm: f64,
        /// See `x_mm`.
        y_mm: f64,
        /// See `x_mm`.
        heading_deg: f64,
        /// Rows in the record files when it ended (headers not counted).
        rows: RowCounts,
    },
    /// A thickness gauge was taken.
    Gauge {
        /// Mission time, s.
        time_s: f64,
        /// The planned gauge's index.
        gauge: usize,
        /// The leg it was taken on.
        leg: usize,
        /// The reading, mm; none when the probe gave none.
        thickness_mm: Option<f64>,
        /// Its row in `gauges.csv`, from 1.
        row: u64,
    },
    /// A line-scan segment was closed: its samples are rows `first..=last` of `scans.csv`.
    ScanClosed {
        /// Mission time, s.
        time_s: f64,
        /// The leg.
        leg: usize,
        /// The line.
        line: Option<usize>,
        /// First sample row, from 1 (none: the segment had no samples).
        first_row: Option<u64>,
        /// Last sample row.
        last_row: Option<u64>,
    },
    /// A recordable indication was found on a scan.
    Indication {
        /// Mission time, s.
        time_s: f64,
        /// The leg.
        leg: usize,
        /// Where, plate frame, mm.
        x_mm: f64,
        /// See `x_mm`.
        y_mm: f64,
    },
    /// Follow-up legs were queued around indications, and the rest re-planned.
    FollowUp {
        /// Mission time, s.
        time_s: f64,
        /// After this leg.
        after_leg: usize,
        /// Follow-up legs queued.
        legs: usize,
        /// Legs of the mission re-planned after them.
        replanned: usize,
        /// The flagged runs of samples they raster around, plate frame, mm: `[from x, from y,
        /// to x, to y]` (what re-planning needs to lay the same legs again).
        around: Vec<[f64; 4]>,
        /// The estimated pose the re-planning started from, mm.
        from_mm: [f64; 2],
    },
    /// A session went on with a run an earlier one left unfinished: the leg it was in is
    /// driven again from its start, and what that leg had recorded is superseded.
    Resumed {
        /// Mission time the session goes on from, s.
        time_s: f64,
        /// The session, from 2.
        session: u32,
        /// The leg driven again from its start (none: the run was between legs).
        leg: Option<usize>,
        /// The rows the interrupted leg had written, superseded by its second pass.
        superseded: RowSpan,
        /// Bytes of rows torn by the interruption, cut off the record files.
        cut_bytes: u64,
        /// The session's Foxglove recording (a new file per session).
        recording: Option<String>,
    },
    /// The session ended.
    Stop {
        /// Mission time, s.
        time_s: f64,
        /// Completed, aborted, drive-fault, …
        kind: String,
        /// Why.
        message: String,
        /// The leg it stopped in, if mid-leg.
        leg: Option<usize>,
        /// The part it came from (`frame-source`, `localizer`, `drive`, `probe`), if one.
        #[serde(default)]
        part: Option<String>,
    },
}

/// Rows of the record files at a point of the run (headers not counted).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RowCounts {
    /// `track.csv`.
    pub track: u64,
    /// `scans.csv`.
    pub scans: u64,
    /// `gauges.csv`.
    pub gauges: u64,
}

/// Rows `from + 1 ..= to` of each record file (headers not counted).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RowSpan {
    /// Rows before the span.
    pub from: RowCounts,
    /// The span's last rows.
    pub to: RowCounts,
}

impl RowSpan {
    /// Whether row `row` (from 1) of `file` lies in the span; files without rows in the
    /// journal's counts never do.
    pub fn holds(&self, file: crate::RunFile, row: u64) -> bool {
        let pick = |c: &RowCounts| match file {
            crate::RunFile::Track => Some(c.track),
            crate::RunFile::Scans => Some(c.scans),
            crate::RunFile::Gauges => Some(c.gauges),
            _ => None,
        };
        matches!((pick(&self.from), pick(&self.to)), (Some(a), Some(b)) if row > a && row <= b)
    }
}

/// The rows of `file` in `folder` the run stands by: every whole row but those a resumption
/// superseded (a leg's first pass, driven again), as its journal says. Rows come with their
/// line numbers; without a journal every row counts.
pub fn current_rows<T: serde::de::DeserializeOwned>(
    folder: &crate::RunFolder,
    file: crate::RunFile,
) -> Result<Vec<(u64, T)>, crate::RecordError> {
    let rows = crate::read_rows::<T>(&folder.path(file))?;
    let path = folder.path(crate::RunFile::Journal);
    let spans: Vec<RowSpan> = match read(&path) {
        Ok(r) => r
            .entries
            .iter()
            .filter_map(|e| match &e.event {
                Event::Resumed { superseded, .. } => Some(*superseded),
                _ => None,
            })
            .collect(),
        Err(JournalError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {
            Vec::new()
        }
        Err(e) => {
            return Err(crate::RecordError::Io {
                path,
                source: e.into(),
            });
        }
    };
    // A row's line is its number plus the header's.
    Ok(rows
        .into_iter()
        .filter(|(line, _)| !spans.iter().any(|s| s.holds(file, line - 1)))
        .collect())
}

/// A numbered journal entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// From 1, across every session of the run.
    pub seq: u64,
    /// What happened.
    #[serde(flatten)]
    pub event: Event,
}

/// A journal read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Read {
    /// Every whole entry, in order.
    pub entries: Vec<Entry>,
    /// Bytes of a torn last line dropped (0: none), and where the whole lines end.
    pub torn_bytes: usize,
    /// Length of the file's whole lines, bytes: where appending goes on.
    pub whole_len: u64,
}

/// The journal open for appending.
#[derive(Debug)]
pub struct Journal {
    file: File,
    path: PathBuf,
    next: u64,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> JournalError + '_ {
    move |source| JournalError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The line of `entry`, newline included.
fn line_of(entry: &Entry) -> String {
    let json = serde_json::to_string(entry).expect("journal entries serialise");
    format!("{:08x} {json}\n", crc32fast::hash(json.as_bytes()))
}

/// The entry of one line (without its newline), or why not.
fn parse(line: &str) -> Result<Entry, String> {
    let (crc, json) = line
        .split_once(' ')
        .ok_or_else(|| "no checksum".to_string())?;
    let crc = u32::from_str_radix(crc, 16).map_err(|_| format!("bad checksum field {crc:?}"))?;
    if crc32fast::hash(json.as_bytes()) != crc {
        return Err("checksum does not match".into());
    }
    serde_json::from_str(json).map_err(|e| format!("not an entry: {e}"))
}

/// Reads the journal at `path`. A last line that is incomplete or fails its checksum (a write
/// torn by a power cut) is dropped and counted in [`Read::torn_bytes`]; any earlier bad line, or
/// entries out of sequence, is [`JournalError::Damaged`].
pub fn read(path: &Path) -> Result<Read, JournalError> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    let mut entries = Vec::new();
    let mut pos = 0usize;
    let mut number = 0usize;
    while pos < bytes.len() {
        number += 1;
        let end = bytes[pos..].iter().position(|&b| b == b'\n');
        let (line, next) = match end {
            Some(e) => (&bytes[pos..pos + e], pos + e + 1),
            None => (&bytes[pos..], bytes.len()),
        };
        let last = next >= bytes.len();
        let parsed = std::str::from_utf8(line)
            .map_err(|_| "not UTF-8".to_string())
            .and_then(parse);
        match parsed {
            Ok(entry) if end.is_some() => {
                let want = entries.len() as u64 + 1;
                if entry.seq != want {
                    return Err(JournalError::Damaged {
                        path: path.to_path_buf(),
                        line: number,
                        message: format!("entry {} where entry {want} was due", entry.seq),
                    });
                }
                entries.push(entry);
            }
            // A whole entry without its newline is still a torn write: the run never went on
            // from it, so it is dropped like any torn line.
            Ok(_) | Err(_) if last => {
                return Ok(Read {
                    entries,
                    torn_bytes: bytes.len() - pos,
                    whole_len: pos as u64,
                });
            }
            Ok(_) => unreachable!("a line followed by more is whole"),
            Err(message) => {
                return Err(JournalError::Damaged {
                    path: path.to_path_buf(),
                    line: number,
                    message,
                });
            }
        }
        pos = next;
    }
    Ok(Read {
        entries,
        torn_bytes: 0,
        whole_len: bytes.len() as u64,
    })
}

impl Journal {
    /// Starts a new journal at `path` (an existing file is refused: records are never
    /// overwritten).
    pub fn create(path: &Path) -> Result<Journal, JournalError> {
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(io(path))?;
        sync_dir(path).map_err(io(path))?;
        Ok(Journal {
            file,
            path: path.to_path_buf(),
            next: 1,
        })
    }

    /// Goes on with the journal at `path` after the entries `read` found: a torn last line
    /// is cut off first (it was never a record), then entries are appended after the last.
    pub fn resume(path: &Path, read: &Read) -> Result<Journal, JournalError> {
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io(path))?;
        file.set_len(read.whole_len).map_err(io(path))?;
        file.sync_all().map_err(io(path))?;
        let mut j = Journal {
            file,
            path: path.to_path_buf(),
            next: read.entries.len() as u64 + 1,
        };
        use std::io::Seek;
        j.file
            .seek(std::io::SeekFrom::End(0))
            .map_err(io(&j.path))?;
        Ok(j)
    }

    /// The journal's file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends `event` and waits until it is on the disk.
    pub fn append(&mut self, event: Event) -> Result<(), JournalError> {
        let entry = Entry {
            seq: self.next,
            event,
        };
        let line = line_of(&entry);
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.sync_data())
            .map_err(io(&self.path))?;
        self.next += 1;
        Ok(())
    }
}

/// Syncs the directory holding `path`, so that a file just made survives a power cut too.
fn sync_dir(path: &Path) -> std::io::Result<()> {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => File::open(d)?.sync_all(),
        _ => Ok(()),
    }
}

/// SHA-256 of `bytes`, hex: how the journal names the mission and plan it was made from.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("planner-journal-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d.join("journal.log")
    }

    fn leg(n: usize) -> Event {
        Event::LegStarted {
            time_s: n as f64 * 10.0,
            leg: n,
            kind: "scan".into(),
            line: Some(n),
        }
    }

    #[test]
    fn entries_read_back_in_order_and_a_torn_tail_is_dropped_at_every_cut() {
        let p = scratch("torn");
        let mut j = Journal::create(&p).unwrap();
        for n in 1..=4 {
            j.append(leg(n)).unwrap();
        }
        drop(j);
        let whole = std::fs::read(&p).unwrap();
        let all = read(&p).unwrap();
        assert_eq!(all.entries.len(), 4);
        assert_eq!(all.torn_bytes, 0);
        assert_eq!(all.entries[2].event, leg(3));
        // Cut the file at every byte of the last line: the first three entries survive, the
        // fourth is dropped as torn, never misread.
        let third_end = whole.len() - line_of(&all.entries[3]).len();
        for cut in third_end..whole.len() {
            std::fs::write(&p, &whole[..cut]).unwrap();
            let r = read(&p).unwrap();
            assert_eq!(r.entries.len(), 3, "cut at {cut}");
            assert_eq!(r.torn_bytes, cut - third_end);
            assert_eq!(r.whole_len, third_end as u64);
        }
        // Resuming cuts the torn bytes off and numbers on.
        std::fs::write(&p, &whole[..whole.len() - 5]).unwrap();
        let r = read(&p).unwrap();
        let mut j = Journal::resume(&p, &r).unwrap();
        j.append(leg(9)).unwrap();
        let r = read(&p).unwrap();
        assert_eq!(r.entries.len(), 4);
        assert_eq!(r.entries[3].seq, 4);
        assert_eq!(r.entries[3].event, leg(9));
    }

    #[test]
    fn a_damaged_line_before_the_last_is_an_error_naming_it() {
        let p = scratch("damaged");
        let mut j = Journal::create(&p).unwrap();
        for n in 1..=3 {
            j.append(leg(n)).unwrap();
        }
        drop(j);
        let text = std::fs::read_to_string(&p).unwrap();
        // One digit of the second entry's time changed: its checksum no longer matches.
        let bad = text.replacen("\"time_s\":20.0", "\"time_s\":29.0", 1);
        assert_ne!(bad, text);
        std::fs::write(&p, bad).unwrap();
        match read(&p) {
            Err(JournalError::Damaged { line, message, .. }) => {
                assert_eq!(line, 2);
                assert!(message.contains("checksum"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        // Two runs' journals pasted together: out of sequence.
        let one = text.lines().next().unwrap();
        std::fs::write(&p, format!("{text}{one}\n")).unwrap();
        match read(&p) {
            Err(JournalError::Damaged { line, message, .. }) => {
                assert_eq!(line, 4);
                assert!(message.contains("entry 1 where entry 4"), "{message}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn an_existing_journal_is_never_overwritten() {
        let p = scratch("exists");
        Journal::create(&p).unwrap().append(leg(1)).unwrap();
        assert!(Journal::create(&p).is_err());
        assert_eq!(read(&p).unwrap().entries.len(), 1);
    }

    #[test]
    fn sha256_is_the_standard_digest() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn a_resumptions_superseded_rows_are_left_out_of_the_current_ones() {
        let dir = scratch("superseded");
        let folder = crate::RunFolder::at(dir.parent().unwrap());
        let mut w =
            crate::CsvWriter::<crate::rows::GaugeRow>::create(&folder.path(crate::RunFile::Gauges))
                .unwrap();
        let zero = crate::Fixed::new(0.0);
        let row = |id: &str| crate::rows::GaugeRow {
            id: id.into(),
            x_mm: zero,
            y_mm: zero,
            thickness_mm: Some(crate::Fixed::new(12.0)),
            time_s: crate::Fixed::new(1.0),
            leg: 1,
            planned_x_mm: zero,
            planned_y_mm: zero,
            true_x_mm: None,
            true_y_mm: None,
            readings: Some(1),
            spread_mm: Some(crate::Fixed::new(0.0)),
            echoes: None,
            rejected: None,
        };
        for id in ["G1", "G2", "G2", "G3"] {
            w.row(&row(id)).unwrap();
        }
        let mut j = Journal::create(&folder.path(crate::RunFile::Journal)).unwrap();
        let span = RowSpan {
            from: RowCounts {
                gauges: 1,
                ..RowCounts::default()
            },
            to: RowCounts {
                gauges: 2,
                ..RowCounts::default()
            },
        };
        j.append(Event::Resumed {
            time_s: 2.0,
            session: 2,
            leg: Some(1),
            superseded: span,
            cut_bytes: 0,
            recording: None,
        })
        .unwrap();
        assert!(!span.holds(crate::RunFile::Gauges, 1) && span.holds(crate::RunFile::Gauges, 2));
        assert!(!span.holds(crate::RunFile::Scans, 2) && !span.holds(crate::RunFile::Log, 2));
        let kept: Vec<String> =
            current_rows::<crate::rows::GaugeRow>(&folder, crate::RunFile::Gauges)
                .unwrap()
                .into_iter()
                .map(|(_, g)| g.id)
                .collect();
        let _ = std::fs::remove_dir_all(dir.parent().unwrap());
        assert_eq!(kept, ["G1", "G2", "G3"]);
    }
}
