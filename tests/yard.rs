//! The yard on loopback: an office and three crawlers, each its own `planner` process on
//! 127.0.0.1, a delivery of six plates. SQLite by default; PostgreSQL when PLANNER_YARD_DB
//! names one (CI starts a server and runs this module again against it).

use crate::common::{root, scratch};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

struct Yard {
    dir: PathBuf,
    db: String,
    endpoint: String,
    http: String,
    config: PathBuf,
    office: Option<Child>,
}

const KEY: &str = "yard-test-key";

impl Yard {
    fn new(name: &str) -> Yard {
        let dir = scratch("yard", name);
        std::fs::create_dir_all(&dir).unwrap();
        let db = match std::env::var("PLANNER_YARD_DB") {
            // A fresh schema per test on the server: the URL's database, tables dropped first.
            Ok(url) if !url.is_empty() => url,
            _ => format!("sqlite://{}", dir.join("yard.db").display()),
        };
        let config = dir.join("office.yaml");
        std::fs::write(
            &config,
            format!(
                "yard: test-{}\nkey: {KEY}\ncrawlers: [alpha, bravo, charlie]\nsetup_s: 300\ngrace_s: 3\n",
                std::process::id()
            ),
        )
        .unwrap();
        Yard {
            dir,
            db,
            endpoint: format!("tcp/127.0.0.1:{}", free_port()),
            http: format!("127.0.0.1:{}", free_port()),
            config,
            office: None,
        }
    }

    fn yard_name(&self) -> String {
        format!("test-{}", std::process::id())
    }

    fn start_office(&mut self) {
        let log = std::fs::File::create(self.dir.join(format!(
            "office-{}.log",
            std::fs::read_dir(&self.dir).unwrap().count()
        )))
        .unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_planner"))
            .args([
                "yard",
                "serve",
                "--db",
                &self.db,
                "--listen",
                &self.endpoint,
            ])
            .args(["--http", &self.http, "--config"])
            .arg(&self.config)
            .current_dir(root())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .unwrap();
        self.office = Some(child);
    }

    fn join(&self, name: &str, key: &str) -> Child {
        let log = std::fs::File::create(self.dir.join(format!("{name}.log"))).unwrap();
        Command::new(env!("CARGO_BIN_EXE_planner"))
            .args(["yard", "join", "--name", name, "--connect", &self.endpoint])
            .args(["--yard", &self.yard_name(), "--key", key, "--db-cache"])
            .arg(self.dir.join(name))
            .current_dir(root())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .unwrap()
    }

    fn command(&self, args: &[&str]) -> std::process::Output {
        self.command_via(args, &self.endpoint, None)
    }

    /// `planner yard ARGS` against `endpoint` with the Zenoh configuration `zenoh` (none: the
    /// yard's defaults, plain TCP).
    fn command_via(
        &self,
        args: &[&str],
        endpoint: &str,
        zenoh: Option<&Path>,
    ) -> std::process::Output {
        let mut c = Command::new(env!("CARGO_BIN_EXE_planner"));
        c.arg("yard").args(args).args([
            "--connect",
            endpoint,
            "--yard",
            &self.yard_name(),
            "--key",
            KEY,
        ]);
        if let Some(z) = zenoh {
            c.arg("--zenoh-config").arg(z);
        }
        c.current_dir(root()).output().unwrap()
    }

    fn status(&self) -> Value {
        let o = self.command(&["status", "--json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    }

    /// Waits for `what` of the status, failing with the office's view after `limit`.
    fn wait(&self, limit: Duration, what: &str, f: impl Fn(&Value) -> bool) -> Value {
        poll(limit, Duration::from_millis(500), || {
            let s = self.status();
            if f(&s) {
                Ok(s)
            } else {
                Err(format!(
                    "{what}; the yard: {}",
                    serde_json::to_string_pretty(&s).unwrap()
                ))
            }
        })
    }

    fn kill_office(&mut self) {
        if let Some(mut c) = self.office.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Drop for Yard {
    fn drop(&mut self) {
        self.kill_office();
    }
}

fn plates_in(s: &Value, state: &str) -> usize {
    s["plates"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["state"] == state)
        .count()
}

fn running_on<'a>(s: &'a Value, crawler: &str) -> Option<&'a Value> {
    s["plates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["state"] == "running" && p["crawler"] == crawler)
}

fn kill(c: &mut Child) {
    let _ = c.kill();
    let _ = c.wait();
}

fn sent(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir.join("sent"))
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default()
}

#[test]
fn a_delivery_of_six_plates_is_inspected_once_each_through_a_lost_crawler_and_an_office_restart() {
    let mut y = Yard::new("delivery");
    reset_postgres(&y.db);
    y.start_office();
    let note = root().join("tests/yard/delivery.csv");
    let template = root().join("tests/yard/template.yaml");
    let o = y.command(&[
        "add",
        note.to_str().unwrap(),
        "--template",
        template.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 6);
    // The same plate again while it is queued: refused, named.
    let o = y.command(&[
        "add",
        note.to_str().unwrap(),
        "--template",
        template.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("YT-1 is already in the queue"));

    // An unknown crawler and a wrong key are refused; a crawler of the yard is welcome.
    let mut mallory = y.join("mallory", KEY);
    let mut wrong = y.join("bravo", "not-the-key");
    assert!(!mallory.wait().unwrap().success());
    assert!(!wrong.wait().unwrap().success());
    let log = std::fs::read_to_string(y.dir.join("mallory.log")).unwrap();
    assert!(log.contains("not a crawler of this yard"), "{log}");
    let log = std::fs::read_to_string(y.dir.join("bravo.log")).unwrap();
    assert!(log.contains("wrong or missing yard key"), "{log}");

    let t0 = Instant::now();
    let mut alpha = y.join("alpha", KEY);
    let mut bravo = y.join("bravo", KEY);
    let mut charlie = y.join("charlie", KEY);
    let s = y.wait(Duration::from_secs(60), "three plates running", |s| {
        plates_in(s, "running") == 3
    });
    // Every crawler has its plate, and each assignment says why.
    for c in ["alpha", "bravo", "charlie"] {
        let p = running_on(&s, c).unwrap_or_else(|| panic!("{c} has no plate: {s}"));
        assert!(
            p["explanation"]
                .as_str()
                .unwrap()
                .contains("inspecting as run")
        );
    }
    let queued = s["plates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["state"] == "queued")
        .unwrap();
    assert!(
        queued["explanation"]
            .as_str()
            .unwrap()
            .starts_with("planned for "),
        "{queued}"
    );

    // Charlie is lost mid-mission: its plate goes back to the queue and another completes it.
    let s = y.wait(Duration::from_secs(60), "charlie past its first leg", |s| {
        s["crawlers"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["name"] == "charlie" && c["live"]["leg"].as_u64().unwrap_or(0) >= 2)
    });
    let lost = running_on(&s, "charlie").unwrap()["plate_id"]
        .as_str()
        .unwrap()
        .to_string();
    kill(&mut charlie);
    y.wait(Duration::from_secs(30), "charlie's plate re-queued", |s| {
        s["plates"].as_array().unwrap().iter().any(|p| {
            p["plate_id"] == lost.as_str() && p["state"] != "running"
                || p["plate_id"] == lost.as_str() && p["crawler"] != "charlie"
        })
    });

    // The office killed mid-delivery and restarted on its database: the crawlers carry on.
    y.wait(Duration::from_secs(120), "a plate done", |s| {
        plates_in(s, "done") >= 1
    });
    y.kill_office();
    std::thread::sleep(Duration::from_secs(2));
    y.start_office();
    let s = y.wait(Duration::from_secs(300), "every plate done", |s| {
        plates_in(s, "done") == 6
    });
    let wall = t0.elapsed();
    eprintln!("six plates on three crawlers (one lost, the office restarted): {wall:?}");
    assert!(
        s["events"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["kind"] == "re-queued" && e["text"].as_str().unwrap().contains("lost"))
    );
    let lost_done = s["plates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["plate_id"] == lost.as_str())
        .unwrap();
    assert_ne!(lost_done["crawler"], "charlie", "{lost_done}");
    // Charlie comes back on its cache: the run it was killed in is uploaded as a stopped run.
    let mut charlie = y.join("charlie", KEY);
    let cut = poll(Duration::from_secs(60), Duration::from_millis(500), || {
        let o = y.command(&["history", "--plate", &lost, "--json"]);
        let runs: Vec<Value> = serde_json::from_slice(&o.stdout).unwrap();
        runs.iter()
            .find(|r| r["crawler"] == "charlie" && r["completed"] == false)
            .cloned()
            .ok_or_else(|| format!("charlie's cut-off run of {lost} is not recorded: {runs:?}"))
    });
    // Its `planner run` made its own safe stop when charlie died: the summary says how it ended.
    assert_ne!(cut["stop_kind"], "no-summary", "{cut}");
    let docs: Vec<&str> = cut["documents"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_str().unwrap())
        .collect();
    for d in ["summary.json", "journal.log", "track.csv"] {
        assert!(docs.contains(&d), "the cut-off run lacks {d}: {docs:?}");
    }
    let log = std::fs::read_to_string(y.dir.join("charlie.log")).unwrap();
    assert!(
        log.contains("was cut off when this crawler stopped"),
        "{log}"
    );

    // Each plate's result in the database exactly once, with its documents.
    for i in 1..=6 {
        let o = y.command(&["history", "--plate", &format!("YT-{i}"), "--json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let runs: Vec<Value> = serde_json::from_slice(&o.stdout).unwrap();
        let completed: Vec<&Value> = runs.iter().filter(|r| r["completed"] == true).collect();
        assert_eq!(completed.len(), 1, "YT-{i}: {runs:?}");
        let docs: Vec<&str> = completed[0]["documents"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d.as_str().unwrap())
            .collect();
        for d in [
            "report.html",
            "evaluation.json",
            "summary.json",
            "journal.log",
            "results.nde",
        ] {
            assert!(docs.contains(&d), "YT-{i} lacks {d}: {docs:?}");
        }
        assert!(!docs.iter().any(|d| d.ends_with(".mcap")));
    }
    let o = y.command(&["history", "--heat", "H-101"]);
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).lines().count(),
        2,
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );

    // A duplicate upload is ignored: alpha sends one of its runs again.
    let alpha_dir = y.dir.join("alpha");
    let first = sent(&alpha_dir)
        .into_iter()
        .next()
        .expect("alpha uploaded a run");
    let again = alpha_dir.join("outbox").join(first.file_name().unwrap());
    std::fs::rename(&first, &again).unwrap();
    poll(Duration::from_secs(30), Duration::from_millis(300), || {
        if again.exists() {
            Err(format!("alpha never re-sent {}", again.display()))
        } else {
            Ok(())
        }
    });
    let log = std::fs::read_to_string(y.dir.join("alpha.log")).unwrap();
    assert!(log.contains("(the office had it already)"), "{log}");
    let s = y.status();
    let uploads = s["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "uploaded")
        .count();
    // Six completed runs and charlie's stopped one; at most one plate completed twice.
    assert!(uploads <= 6 + 1 + 1, "one upload per run: {uploads}");

    // The page, from the database.
    let page = http_get(&y.http, "/");
    assert!(page.contains("EventSource(\"/events\")"));
    let run = lost_done["done_run"].as_str().unwrap();
    let report = http_get(&y.http, &format!("/runs/{run}/report.html"));
    assert!(report.contains(&lost), "the report names its plate");
    kill(&mut alpha);
    kill(&mut bravo);
    kill(&mut charlie);
}

fn http_get(addr: &str, path: &str) -> String {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    assert!(
        out.starts_with("HTTP/1.1 200"),
        "{path}: {}",
        &out[..out.len().min(200)]
    );
    out
}

/// On PostgreSQL, the test starts from empty tables (the schema is the office's to make).
fn reset_postgres(url: &str) {
    if !url.starts_with("postgres") {
        return;
    }
    let o = Command::new("psql")
        .arg(url)
        .args([
            "-c",
            "DROP TABLE IF EXISTS plates, crawlers, runs, documents, events, _sqlx_migrations",
        ])
        .output()
        .expect("psql runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Tries `attempt` every `every` until it gives a value, failing with its last reason once
/// `limit` has passed.
fn poll<T>(limit: Duration, every: Duration, mut attempt: impl FnMut() -> Result<T, String>) -> T {
    let t0 = Instant::now();
    loop {
        match attempt() {
            Ok(v) => return v,
            Err(why) => assert!(t0.elapsed() < limit, "waited {limit:?}: {why}"),
        }
        std::thread::sleep(every);
    }
}

/// A CA and the office's certificate for `localhost` and 127.0.0.1, as PEM files in `dir`:
/// (CA certificate, office certificate, office key).
fn certificates(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    use rcgen::{
        BasicConstraints, CertificateParams, DnType, IsCa, Issuer, KeyPair, KeyUsagePurpose,
    };
    let mut ca = CertificateParams::new(Vec::<String>::new()).unwrap();
    ca.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    ca.distinguished_name
        .push(DnType::CommonName, "yard test CA");
    ca.key_usages = vec![
        KeyUsagePurpose::KeyCertSign,
        KeyUsagePurpose::DigitalSignature,
    ];
    let ca_key = KeyPair::generate().unwrap();
    let ca_cert = ca.self_signed(&ca_key).unwrap();
    let issuer = Issuer::new(ca, ca_key);
    let mut office =
        CertificateParams::new(vec!["localhost".to_string(), "127.0.0.1".to_string()]).unwrap();
    office
        .distinguished_name
        .push(DnType::CommonName, "localhost");
    let key = KeyPair::generate().unwrap();
    let cert = office.signed_by(&key, &issuer).unwrap();
    let paths = (
        dir.join("ca.pem"),
        dir.join("office.pem"),
        dir.join("office.key"),
    );
    std::fs::write(&paths.0, ca_cert.pem()).unwrap();
    std::fs::write(&paths.1, cert.pem()).unwrap();
    std::fs::write(&paths.2, key.serialize_pem()).unwrap();
    paths
}

#[test]
fn over_tls_with_passwords_the_office_answers_only_who_trusts_it_and_has_the_password() {
    let mut y = Yard::new("tls");
    // The transport is what is tested: always SQLite, so that it can run beside the delivery
    // test when that one runs against a PostgreSQL server.
    y.db = format!("sqlite://{}", y.dir.join("yard.db").display());
    let (ca, cert, key) = certificates(&y.dir);
    let users = y.dir.join("users.txt");
    std::fs::write(&users, "alpha:the-right-password\n").unwrap();
    let path = |p: &Path| serde_json::to_string(&p.to_string_lossy()).unwrap();
    let office = y.dir.join("office.json5");
    std::fs::write(
        &office,
        format!(
            r#"{{mode: "peer", scouting: {{multicast: {{enabled: false}}}},
              transport: {{link: {{tls: {{listen_private_key: {}, listen_certificate: {}}}}},
                           auth: {{usrpwd: {{dictionary_file: {}}}}}}}}}"#,
            path(&key),
            path(&cert),
            path(&users)
        ),
    )
    .unwrap();
    // What a crawler or a command is given: the CA to trust (or none) and its password.
    let client = |name: &str, trust: bool, password: &str| {
        let f = y.dir.join(format!("{name}.json5"));
        let tls = if trust {
            format!("tls: {{root_ca_certificate: {}}}", path(&ca))
        } else {
            "tls: {}".to_string()
        };
        std::fs::write(
            &f,
            format!(
                r#"{{mode: "peer", scouting: {{multicast: {{enabled: false}}}},
                  connect: {{timeout_ms: 5000, exit_on_failure: true}},
                  transport: {{link: {{{tls}}},
                               auth: {{usrpwd: {{user: "alpha", password: "{password}"}}}}}}}}"#
            ),
        )
        .unwrap();
        f
    };
    let right = client("right", true, "the-right-password");
    let wrong = client("wrong", true, "a-guess");
    let untrusting = client("untrusting", false, "the-right-password");
    let port = free_port();
    let log = std::fs::File::create(y.dir.join("office.log")).unwrap();
    y.office = Some(
        Command::new(env!("CARGO_BIN_EXE_planner"))
            .args(["yard", "serve", "--db", &y.db])
            .args(["--listen", &format!("tls/127.0.0.1:{port}")])
            .args(["--http", &y.http, "--config"])
            .arg(&y.config)
            .arg("--zenoh-config")
            .arg(&office)
            .current_dir(root())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .unwrap(),
    );
    let tls = format!("tls/localhost:{port}");
    // The office up: a command over TLS that trusts its CA and has the password is answered.
    let answered = poll(Duration::from_secs(60), Duration::from_millis(500), || {
        let o = y.command_via(&["status", "--json"], &tls, Some(&right));
        if o.status.success() {
            return Ok(o);
        }
        Err(format!(
            "never answered over TLS: {}\noffice: {}",
            String::from_utf8_lossy(&o.stderr),
            std::fs::read_to_string(y.dir.join("office.log")).unwrap_or_default()
        ))
    });
    let s: Value = serde_json::from_slice(&answered.stdout).unwrap();
    assert!(s["plates"].is_array(), "{s}");
    // The wrong password, a client that does not trust the office's CA, and plain TCP to the
    // TLS port are not answered.
    for (what, endpoint, zenoh) in [
        ("the wrong password", tls.as_str(), Some(wrong.as_path())),
        (
            "no trust in the office's CA",
            tls.as_str(),
            Some(untrusting.as_path()),
        ),
        ("plain TCP", &format!("tcp/127.0.0.1:{port}"), None),
    ] {
        let o = y.command_via(&["status", "--json"], endpoint, zenoh);
        assert!(
            !o.status.success(),
            "answered with {what}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
}
