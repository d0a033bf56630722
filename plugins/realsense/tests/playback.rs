//! A `.bag` written by the Intel SDK's own software device and recorder (the fixture script
//! `fixtures/make_bag.py`, from frames rendered by `planner render`), played back through
//! realsense-rust: frame count, intrinsics, depth scale and every pixel as written.
//!
//! Needs the `realsense` feature and `PLANNER_REALSENSE_FIXTURE`, the folder holding the
//! rendered frames, `camera.yaml` and `fixture.bag` (`.ci/realsense` makes it).
#![cfg(feature = "realsense")]

use planner_realsense::RealsenseConfig;
use planner_realsense::camera::RealsenseSource;
use planner_sdk::FrameSource;
use std::path::PathBuf;

fn fixture() -> PathBuf {
    PathBuf::from(std::env::var("PLANNER_REALSENSE_FIXTURE").expect(
        "PLANNER_REALSENSE_FIXTURE names the folder with fixture.bag and the frames it was made from",
    ))
}

fn png(path: &std::path::Path) -> (u32, u32, Vec<u16>) {
    let mut d = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    d.set_transformations(png::Transformations::IDENTITY);
    let mut r = d.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    let px = buf[..info.buffer_size()]
        .chunks_exact(2)
        .map(|b| u16::from_be_bytes([b[0], b[1]]))
        .collect();
    (info.width, info.height, px)
}

#[test]
fn the_recording_plays_back_exactly_as_written() {
    let dir = fixture();
    let mut pngs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    pngs.sort();
    assert!(pngs.len() >= 10, "{} frames in the fixture", pngs.len());
    let mut s = RealsenseSource::new(RealsenseConfig::playback(dir.join("fixture.bag"))).unwrap();
    s.start().expect("playback starts");
    let k = s.intrinsics();
    assert_eq!((k.width, k.height), (848, 480));
    assert_eq!((k.fx, k.fy, k.ppx, k.ppy), (426.0, 426.0, 424.0, 240.0));
    assert!((k.depth_scale - 0.001).abs() < 1e-9, "{}", k.depth_scale);
    let mut n = 0;
    while let Some((fk, frame)) = planner_realsense::Recording::next_frame(&mut s).unwrap() {
        assert_eq!(fk, k);
        let frame = frame.to_vec();
        let (w, h, expected) = png(&pngs[n]);
        assert_eq!((w, h), (k.width, k.height));
        assert_eq!(s.frame_number, n as u64 + 1);
        let differ = frame.iter().zip(&expected).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "frame {}: {differ} pixels differ", n + 1);
        n += 1;
        assert!(n <= pngs.len(), "more frames than were written");
    }
    assert_eq!(n, pngs.len(), "frames played back");
    assert!(s.ended());
    // As a run's frame source, the end of the recording is an error with its reason.
    let e = s.frame(0.0).unwrap_err().to_string();
    assert!(e.contains("fixture.bag ended after frame 20"), "{e}");
    s.stop().unwrap();
}

#[test]
fn decimation_shrinks_the_frame_and_its_intrinsics() {
    let mut cfg = RealsenseConfig::playback(fixture().join("fixture.bag"));
    cfg.post_processing.decimation = Some(2);
    let mut s = RealsenseSource::new(cfg).unwrap();
    s.start().unwrap();
    let k = s.intrinsics();
    assert_eq!((k.width, k.height), (424, 240));
    assert!((k.fx - 213.0).abs() < 1.0, "{}", k.fx);
    assert_eq!(s.frame(0.0).unwrap().unwrap().len(), 424 * 240);
}

#[test]
fn no_camera_is_a_clear_error() {
    let mut s = RealsenseSource::new(RealsenseConfig::default()).unwrap();
    let e = s.start().unwrap_err().to_string();
    assert!(e.contains("RealSense: no camera found"), "{e}");
    let mut s = RealsenseSource::new(RealsenseConfig {
        serial: Some("123456789012".into()),
        ..RealsenseConfig::default()
    })
    .unwrap();
    let e = s.start().unwrap_err().to_string();
    assert!(
        e.contains("no camera with serial 123456789012 (found: none)"),
        "{e}"
    );
}

#[test]
fn a_missing_recording_is_named_before_the_sdk_starts() {
    let e = planner_realsense::open(RealsenseConfig::playback("/no/such/run.bag"))
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("realsense.file: /no/such/run.bag"), "{e}");
}
