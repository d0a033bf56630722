//! The workspace's integration tests, in one binary (each test binary links the whole engine):
//! most run the real `planner` binary on missions and read what it leaves behind; some drive
//! the engine's crates directly. The RealSense and ROS 2 tests are binaries of their own, built
//! only with their cargo features.

mod common;

mod acceptance;
mod can_drive;
mod eval;
mod instruments;
mod invalid_missions;
mod journal;
mod localize;
mod missions;
mod patterns;
mod plugins;
mod properties;
mod recording;
mod resume;
mod run;
mod verdict;
mod yard;

/// The scratch a passing test asked for is gone when its thread ends; a failing one's stays.
#[test]
fn scratch_is_kept_only_for_failures() {
    let write = |name: &str| {
        let d = common::scratch("scratch", name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("record"), b"kept").unwrap();
        d
    };
    let passed = std::thread::spawn(move || write("passed")).join().unwrap();
    let failed = common::base().join("scratch-failed");
    let panicked = std::thread::spawn(move || {
        write("failed");
        panic!("a deliberate failure, to keep its scratch");
    })
    .join();
    assert!(panicked.is_err());
    assert!(!passed.exists(), "{} was left behind", passed.display());
    assert!(
        failed.join("record").exists(),
        "{} was removed",
        failed.display()
    );
    std::fs::remove_dir_all(&failed).unwrap();
}
