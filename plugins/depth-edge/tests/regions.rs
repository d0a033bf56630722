//! The robust mode's regions: it reads no pixel outside them, so a frame rendered only in them
//! (as the simulator renders when asked) gets the same answer as the whole frame, along a leg
//! from the first frame (no previous estimate) to the edge ahead, on every side and profile.

mod common;

use common::*;
use planner_depth_edge::Mode;
use planner_scene::{Profile, Renderer, Scene, Shot, profile, truth};
use planner_sdk::{
    DepthFrame, EdgeEstimate, EdgeSide, EstimateQuality, Intrinsics, Localization,
    LocalizationContext, Localizer, PlateEdge, Pose2, Travel,
};

/// Frames along a leg east on `scene` following the south edge 0.2 m off, `previous` the
/// truth (as a tracking filter would have it) except on the first frame. Each frame is
/// localized whole, and rendered again only in the regions the localizer declares, over a
/// buffer of garbage; the two answers must be equal. Returns the answers given and the share
/// of the frame the regions held, on average.
fn same_answers(scene: &Scene, p: &Profile, side: EdgeSide) -> (usize, f64) {
    let (k, mount) = (Intrinsics::D435_848X480, nominal_mount());
    let (mut whole_loc, mut part_loc) = (localizer(Mode::Robust), localizer(Mode::Robust));
    let (mut whole_r, mut part_r) = (Renderer::new(9), Renderer::new(9).with_threads(2));
    let (mut whole, mut part) = (Vec::new(), Vec::new());
    let (edge, heading, y) = match side {
        EdgeSide::Right => (PlateEdge::South, 0.02, 0.2),
        EdgeSide::Left => (PlateEdge::North, -0.02, scene.width - 0.2),
    };
    let (mut answered, mut share, mut frames) = (0, 0.0, 0);
    for (i, x) in (0..24).map(|i| (i, 0.3 + 0.062 * i as f64)) {
        let pose = Pose2::new(x, y, heading);
        let t = truth(scene, &pose, edge, Travel::East);
        let previous = (i > 0).then(|| EdgeEstimate {
            edge_side: side,
            parallel_distance: t.parallel_distance,
            skew: t.skew,
            perpendicular_distance: (t.perpendicular_distance < 1.2)
                .then_some(t.perpendicular_distance),
            quality: EstimateQuality::default(),
        });
        let ctx = LocalizationContext {
            mount: &mount,
            plate_thickness: scene.thickness,
            edge_side: side,
            raster_start: None,
            previous: previous.as_ref(),
        };
        let shot = Shot {
            pose,
            mount,
            intrinsics: k,
        };
        let regions = part_loc
            .regions(&k, &ctx)
            .expect("the robust mode declares its regions")
            .clone();
        whole_r.render(scene, &shot, p, &mut whole);
        // Garbage where nothing is rendered: depths that look like plate and floor in turn.
        part.clear();
        part.extend((0..whole.len()).map(|i| [0, 400, 65535, 700][i % 4]));
        part_r.render_in(scene, &shot, p, Some(&regions), &mut part);
        let answer = |loc: &mut planner_depth_edge::DepthEdge, data: &[u16]| {
            let frame = DepthFrame {
                data,
                intrinsics: &k,
                time_s: 0.0,
            };
            loc.localize(&frame, &ctx).expect("no plugin fault")
        };
        let (a, b) = (answer(&mut whole_loc, &whole), answer(&mut part_loc, &part));
        assert_eq!(a, b, "{} {side} at x = {x:.2}: answers differ", p.name);
        answered += usize::from(matches!(a, Localization::Estimate(_)));
        share += regions.pixels(k.width, k.height) as f64 / (k.width * k.height) as f64;
        frames += 1;
    }
    (answered, share / frames as f64)
}

#[test]
fn a_frame_rendered_only_in_the_regions_gets_the_whole_frames_answer() {
    let bowed = Scene {
        edge_radius: 0.003,
        bow: 0.006,
        ..Scene::flat(2.0, 1.0, 0.02)
    };
    let thin = Scene::flat(2.0, 1.0, 0.008);
    for (scene, name, side) in [
        (&paper_scene(), "steel-240lux", EdgeSide::Right),
        (&paper_scene(), "steel-240lux", EdgeSide::Left),
        (&bowed, "steel-2lux", EdgeSide::Right),
        (&thin, "steel-886lux", EdgeSide::Left),
        (&paper_scene(), "steel-240lux-per-pixel", EdgeSide::Right),
    ] {
        let p = profile::by_name(name).unwrap();
        let (answered, share) = same_answers(scene, &p, side);
        println!(
            "{name} {side}: {answered} of 24 answered, regions {:.0} % of the frame",
            share * 100.0
        );
        // Not a vacuous equality: most frames answer, and the regions leave most pixels out.
        assert!(answered >= 12, "{name} {side}: {answered} answered");
        assert!(
            share < 0.7,
            "{name} {side}: regions {share:.2} of the frame"
        );
    }
}
