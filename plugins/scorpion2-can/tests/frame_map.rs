//! The frame-map profile on the in-memory bus against a simulated crawler: wire bytes,
//! scaling and inversion, rolling counter, feedback watch, crawler faults and reset.

use planner_scorpion2_can::frame_map::device::{FrameMapCrawler, codes};
use planner_scorpion2_can::{Config, Crawler, Simulated};
use planner_sdk::{Drive, WheelSpeeds};
use serde_json::json;
use std::time::Duration;

const CRAWLER: Crawler = Crawler {
    wheel_radius: 0.03,
    counts_per_rev: 1024.0,
};

fn map() -> serde_json::Value {
    json!({
        "interface": "sim",
        "profile": "frame-map",
        "frame_map": {
            "command": {
                "id": 0x210,
                "left_speed": {"byte": 0, "bits": 16, "signed": true, "scale": 0.1},
                "right_speed": {"byte": 2, "bits": 16, "signed": true, "endian": "big", "scale": -0.1},
                "enable": {"byte": 4, "bit": 0},
                "estop": {"byte": 4, "bit": 1},
                "fault_reset": {"byte": 4, "bit": 2},
                "counter": {"byte": 7, "bit": 4, "bits": 4}
            },
            "feedback": [
                {"id": 0x290, "period_ms": 20,
                 "left_counts": {"byte": 0, "bits": 16, "signed": true},
                 "right_counts": {"byte": 2, "bits": 16, "signed": true},
                 "left_speed": {"byte": 4, "bits": 16, "signed": true, "scale": 0.1},
                 "right_speed": {"byte": 6, "bits": 16, "signed": true, "scale": 0.1}},
                {"id": 0x291, "period_ms": 50,
                 "fault": {"byte": 0, "bit": 0}, "enabled": {"byte": 0, "bit": 1},
                 "fault_code": {"byte": 1, "bits": 8}}
            ],
            "heartbeat": {"id": 0x710, "period_ms": 100, "data": [5]},
            "alive_timeout_ms": 200
        }
    })
}

fn up() -> Simulated {
    let c = Config::from_json(&map().to_string()).unwrap();
    let mut s = Simulated::new(&c, CRAWLER, None);
    s.enable().expect("bring-up");
    s
}

fn drive(s: &mut Simulated, l: f64, r: f64, n: usize) -> Result<(), String> {
    for _ in 0..n {
        s.encoders().map_err(|e| e.to_string())?;
        s.command(WheelSpeeds { left: l, right: r }, 0.02)
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn crawler<R>(s: &Simulated, f: impl FnOnce(&mut FrameMapCrawler) -> R) -> R {
    s.bus.with_device(0, f)
}

#[test]
fn the_command_frame_has_the_mapped_bytes_and_a_rolling_counter() {
    let mut s = up();
    s.bus.clear_traffic();
    drive(&mut s, 0.1, 0.05, 1).unwrap();
    let f = *s.bus.sent(0x210).last().unwrap();
    // left 100 mm/s / 0.1 = 1000 = 0x03E8 little-endian; right 50 mm/s / −0.1 = −500 = 0xFE0C
    // big-endian; enable set; counter in the high nibble of byte 7.
    assert_eq!(&f.data()[..5], &[0xE8, 0x03, 0xFE, 0x0C, 0x01]);
    let counters: Vec<u8> = (0..20)
        .map(|_| {
            drive(&mut s, 0.1, 0.05, 1).unwrap();
            s.bus.sent(0x210).last().unwrap().data()[7] >> 4
        })
        .collect();
    for w in counters.windows(2) {
        assert_eq!(w[1], (w[0] + 1) % 16, "{counters:?}");
    }
    assert!(!s.bus.sent(0x710).is_empty(), "host heartbeat sent");
}

#[test]
fn encoders_follow_the_wheels_through_the_16_bit_wrap() {
    let mut s = up();
    // 0.3 m/s for 24 s: 7.2 m, 38 wheel turns, ~39 000 counts: past the 16-bit signal's
    // +32 767.
    drive(&mut s, 0.3, 0.3, 1200).unwrap();
    let e = s.encoders().unwrap();
    let (l, r) = s.bus.wheel_turns();
    assert!(l * 1024.0 > 32_768.0, "the counter wrapped: {l}");
    assert!(
        (e.left as f64 - l * 1024.0).abs() < 40.0,
        "{e:?} vs {}",
        l * 1024.0
    );
    assert!(
        (e.right as f64 - r * 1024.0).abs() < 40.0,
        "{e:?} vs {}",
        r * 1024.0
    );
    let sp = crawler(&s, |c| c.speeds());
    assert!(
        (sp.0 - 0.3).abs() < 1e-9 && (sp.1 - 0.3).abs() < 1e-9,
        "{sp:?}"
    );
}

#[test]
fn a_quiet_crawler_is_a_fault_naming_the_missing_frame() {
    let mut s = up();
    drive(&mut s, 0.1, 0.1, 5).unwrap();
    crawler(&s, |c| c.go_quiet());
    let e = drive(&mut s, 0.1, 0.1, 20).unwrap_err();
    assert!(e.contains("crawler went quiet: no frame 0x290"), "{e}");
}

#[test]
fn the_crawler_stops_itself_on_a_command_timeout_and_the_fault_latches_until_reset() {
    let mut s = up();
    drive(&mut s, 0.1, 0.1, 20).unwrap();
    s.bus.advance(Duration::from_millis(400));
    assert_eq!(crawler(&s, |c| c.fault()), Some(codes::COMMAND_TIMEOUT));
    assert_eq!(crawler(&s, |c| c.speeds()), (0.0, 0.0));
    let e = drive(&mut s, 0.1, 0.1, 1).unwrap_err();
    assert!(e.contains("crawler reports a fault (code 1)"), "{e}");
    assert!(s.enable().is_err(), "latched");
    s.reset().unwrap();
    s.enable().expect("reset clears the crawler's fault");
    assert_eq!(crawler(&s, |c| c.fault()), None);
    drive(&mut s, 0.1, 0.1, 20).unwrap();
    assert!(crawler(&s, |c| c.speeds()).0 > 0.09);
}

#[test]
fn estop_sets_the_estop_flag_and_drops_enable() {
    let mut s = up();
    drive(&mut s, 0.1, 0.1, 20).unwrap();
    s.estop().unwrap();
    let f = *s.bus.sent(0x210).last().unwrap();
    assert_eq!(f.data()[4] & 0x03, 0x02, "estop set, enable clear");
    assert_eq!(&f.data()[..4], &[0, 0, 0, 0]);
    drive(&mut s, 0.1, 0.1, 5).unwrap();
    assert_eq!(crawler(&s, |c| c.speeds()), (0.0, 0.0));
    // Halt, by contrast, keeps enable set with zero speeds.
    let mut s = up();
    drive(&mut s, 0.1, 0.1, 5).unwrap();
    s.stop().unwrap();
    let f = *s.bus.sent(0x210).last().unwrap();
    assert_eq!(f.data()[4] & 0x03, 0x01);
}

#[test]
fn the_crawler_faults_when_the_host_heartbeat_stops() {
    use planner_scorpion2_can::{CanBus, Frame};
    let mut s = up();
    drive(&mut s, 0.05, 0.05, 5).unwrap();
    // Fresh commands keep coming (counter moving) but the heartbeat frame stops.
    let mut raw = s.bus.clone();
    for k in 0..20u8 {
        raw.send(&Frame::new(
            0x210,
            &[0xF4, 0x01, 0xFE, 0x0C, 0x01, 0, 0, k << 4],
        ))
        .unwrap();
        s.bus.advance(Duration::from_millis(20));
    }
    assert_eq!(crawler(&s, |c| c.fault()), Some(codes::HEARTBEAT_LOST));
    assert_eq!(crawler(&s, |c| c.speeds()), (0.0, 0.0));
    let e = drive(&mut s, 0.05, 0.05, 4).unwrap_err();
    assert!(e.contains("code 2"), "{e}");
}

#[test]
fn map_errors_name_the_signal() {
    let mut m = map();
    m["frame_map"]["command"]["right_speed"]["byte"] = json!(1);
    let e = Config::from_json(&m.to_string()).unwrap_err();
    assert!(
        e.contains("frame_map.command.right_speed") && e.contains("already used"),
        "{e}"
    );
    let mut m = map();
    m["frame_map"]["feedback"][0]
        .as_object_mut()
        .unwrap()
        .remove("right_counts");
    let e = Config::from_json(&m.to_string()).unwrap_err();
    assert!(e.contains("odometry needs both encoders"), "{e}");
    let mut m = map();
    m["frame_map"]["alive_timeout_ms"] = json!(40);
    let e = Config::from_json(&m.to_string()).unwrap_err();
    assert!(e.contains("alive_timeout_ms: 40 ms"), "{e}");
}
