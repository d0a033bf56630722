//! Table-driven invalid missions: every file in `tests/invalid/` states, in its first comment
//! lines, the field, the line and a piece of the message `planner validate` must report.
//!
//! ```text
//! # expect-field: control.set_speed_mm_s     (empty for errors serde reports on its own)
//! # expect-line: 17
//! # expect-text: must be a positive number of mm/s
//! ```

use std::path::Path;
use std::process::Command;

struct Expect {
    field: String,
    line: usize,
    text: String,
}

fn expectations(text: &str, file: &Path) -> Expect {
    let get = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("# {key}:")))
            .map(|v| v.trim().to_string())
            .unwrap_or_else(|| panic!("{}: no `# {key}:` line", file.display()))
    };
    Expect {
        field: get("expect-field"),
        line: get("expect-line").parse().expect("expect-line is a number"),
        text: get("expect-text"),
    }
}

#[test]
fn each_invalid_mission_is_rejected_naming_field_and_line() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let dir = root.join("tests/invalid");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 15, "the table has {} cases", files.len());
    for file in files {
        let rel = file
            .strip_prefix(root)
            .unwrap()
            .to_str()
            .unwrap()
            .to_string();
        let e = expectations(&std::fs::read_to_string(&file).unwrap(), &file);
        for sub in ["validate", "plan"] {
            let out = Command::new(env!("CARGO_BIN_EXE_planner"))
                .args([sub, &rel])
                .current_dir(root)
                .output()
                .unwrap();
            assert_eq!(
                out.status.code(),
                Some(1),
                "{rel}: `planner {sub}` must fail with exit 1"
            );
            assert!(
                out.stdout.is_empty(),
                "{rel}: nothing planned or printed on stdout"
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            let prefix = format!("{rel}:{}:", e.line);
            let hit = stderr.lines().any(|l| {
                l.contains(&prefix)
                    && l.contains(&e.text)
                    && (e.field.is_empty() || l.contains(&format!(": {}", e.field)))
            });
            assert!(
                hit,
                "{rel}: expected a line with `{prefix}`, field `{}` and `{}`; got:\n{stderr}",
                e.field, e.text
            );
        }
    }
}
