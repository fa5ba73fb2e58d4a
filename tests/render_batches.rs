//! The path tracer's batched driver against its scalar one: the same film,
//! bit for bit (values, variance, AOVs), and the same ray counts, on the
//! Cornell box, the materials scene (glass, mirror-like metals, an area
//! light and an environment) and Veach's MIS scene (four sphere lights and
//! an environment), for each sampler kind, with Embree and the BVH.

mod render_support;

use ember::accel::Accel;
use ember::film::FilmImage;
use ember::geometry::Ray;
use ember::integrator::{
    BatchContext, CameraBatch, Integrator, LiSample, PathTracer, TraceContext,
};
use ember::render::{MAX_BATCH_LANES, RenderStats};
use render_support::{crate_path, render_file, scaled_cornell};

/// The path tracer with one of its drivers forced: `batched` false, the
/// render loop calls `li` per sample; true, `li_batch` on every backend
/// (the render loop uses it with Embree only). `nudge` alters the first
/// lane of every batch, for the negative control.
struct Driver {
    batched: bool,
    nudge: bool,
}

const SCALAR: Driver = Driver {
    batched: false,
    nudge: false,
};
const BATCHED: Driver = Driver {
    batched: true,
    nudge: false,
};

impl Integrator for Driver {
    fn name(&self) -> &'static str {
        if self.batched {
            "path (batched)"
        } else {
            "path (scalar)"
        }
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        PathTracer.li(ray, cx)
    }

    fn batches(&self, _accel: &dyn Accel) -> bool {
        self.batched
    }

    fn li_batch(&self, batch: &mut CameraBatch, cx: &mut BatchContext<'_>) {
        PathTracer.li_batch(batch, cx);
        if self.nudge {
            if let Some(first) = batch.results.first_mut() {
                first.l += ember::color::Rgb::gray(1e-3);
            }
        }
    }
}

/// Every value of the image as bits, the AOVs it has included.
fn bits(img: &FilmImage) -> Vec<u32> {
    let rgb = |v: &[ember::color::Rgb]| -> Vec<u32> {
        v.iter()
            .flat_map(|c| c.to_array().map(f32::to_bits))
            .collect()
    };
    let mut b = rgb(&img.rgb);
    b.extend(rgb(img.variance.as_ref().expect("variance")));
    if let Some(albedo) = &img.albedo {
        b.extend(rgb(albedo));
    }
    if let Some(normal) = &img.normal {
        b.extend(normal.iter().flat_map(|n| n.to_array().map(f32::to_bits)));
    }
    if let Some(depth) = &img.depth {
        b.extend(depth.iter().map(|d| d.to_bits()));
    }
    b.extend(&img.samples);
    b
}

fn render(
    scene: &str,
    overrides: &[(&str, &str)],
    integrator: &dyn Integrator,
) -> (Vec<u32>, RenderStats) {
    let mut all = vec![
        ("resolution", "40x28"),
        ("spp", "4"),
        ("pass_spp", "2"),
        ("seed", "3"),
        ("threads", "2"),
        ("aovs", "albedo,normal,depth,samples"),
    ];
    all.extend_from_slice(overrides);
    let (_, film, stats) = render_file(&crate_path(scene), &all, Some(integrator));
    (bits(&film.image()), stats)
}

fn backends() -> Vec<&'static str> {
    if ember::accel::embree_available() {
        vec!["bvh", "embree"]
    } else {
        vec!["bvh"]
    }
}

/// Renders `scene` with both drivers, with AOVs and without (where the
/// batched driver's receiver pass prepares the first hits too), and
/// asserts identical films and ray counts; returns the film's bits (with
/// AOVs).
fn assert_drivers_agree(scene: &str, overrides: &[(&str, &str)]) -> Vec<u32> {
    let mut films = vec![];
    for aovs in ["albedo,normal,depth,samples", "none"] {
        let mut overrides = overrides.to_vec();
        overrides.push(("aovs", aovs));
        let (scalar, scalar_stats) = render(scene, &overrides, &SCALAR);
        let (batched, batched_stats) = render(scene, &overrides, &BATCHED);
        let differing = scalar.iter().zip(&batched).filter(|(a, b)| a != b).count();
        assert_eq!(
            (scalar.len(), differing),
            (batched.len(), 0),
            "{scene} {overrides:?}: {differing} values differ"
        );
        assert_eq!(
            scalar_stats.rays, batched_stats.rays,
            "{scene} {overrides:?}"
        );
        assert_eq!(scalar_stats.rejected, batched_stats.rejected);
        films.push(scalar);
    }
    films.swap_remove(0)
}

#[test]
fn batched_and_scalar_drivers_give_bit_identical_films() {
    for accel in backends() {
        for sampler in ["independent", "qmc", "stratified"] {
            let base = [("accel", accel), ("sampler", sampler)];
            let cornell = assert_drivers_agree("scenes/cornell.toml", &base);
            // The films carry light: the comparison is not of black images.
            assert!(cornell.iter().any(|&b| f32::from_bits(b) > 0.1));
            assert_drivers_agree("scenes/materials.toml", &base);
            assert_drivers_agree("scenes/mis.toml", &base);
        }
        let accel = ("accel", accel);
        // Two light samples per vertex, short paths with roulette from the
        // first vertex, the other strategies, clamp and light scale.
        for extra in [
            [("light_samples", "2"), ("strategy", "balance")],
            [("max_depth", "3"), ("rr_depth", "1")],
            [("strategy", "bsdf"), ("clamp", "0.5")],
            [("strategy", "light"), ("light_scale", "2")],
        ] {
            assert_drivers_agree("scenes/materials.toml", &[accel, extra[0], extra[1]]);
            assert_drivers_agree("scenes/mis.toml", &[accel, extra[0], extra[1]]);
        }
    }
}

#[test]
fn drivers_agree_on_boxes_of_extreme_size() {
    // The Cornell box scaled by 10⁻¹⁰ and 10¹² (the largest a scale
    // transform allows, its determinant in f32): distances², areas and
    // error bounds far from 1 in the lanes' light samples and offsets.
    for s in [1e-10, 1e12] {
        let path = scaled_cornell(s);
        for accel in backends() {
            let scene = path.to_str().expect("a UTF-8 path");
            let film = assert_drivers_agree(scene, &[("accel", accel)]);
            assert!(film.iter().any(|&b| f32::from_bits(b) > 0.1), "scale {s:e}");
        }
        std::fs::remove_file(&path).expect("the scratch scene");
    }
}

#[test]
fn drivers_agree_where_the_light_density_needs_f64() {
    // A speck of light at the box's centre, 4·10⁻¹⁹ m wide: 1/A ≈ 6·10³⁶,
    // so r²·(1/A)/|cos θ_l| overflows f32 for receivers that see it at a
    // grazing angle, and those lanes take the f64 density (the sample is
    // then dropped: the density is not an f32 either; 25 chunks of lanes
    // did at this size when this was written); the others keep the f32
    // one. Its power, πLA ≈ 0.5, competes with the ceiling light's.
    let path = scaled_cornell(1.0);
    let mut text = std::fs::read_to_string(&path).expect("the scratch scene");
    text.push_str(
        "\n[[shape]]\nname = \"speck\"\ntype = \"rectangle\"\n\
         emission = [1e36, 1e36, 1e36]\n\
         transform = { matrix = [2e-19, 0, 0, 0, 0, 2e-19, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1] }\n",
    );
    std::fs::write(&path, text).expect("the scratch scene");
    let scene = path.to_str().expect("a UTF-8 path");
    for accel in backends() {
        let film = assert_drivers_agree(scene, &[("accel", accel), ("resolution", "64x48")]);
        assert!(film.iter().any(|&b| f32::from_bits(b) > 0.1));
    }
    std::fs::remove_file(&path).expect("the scratch scene");
}

#[test]
fn drivers_agree_where_flat_and_other_lambert_surfaces_meet() {
    // Around the Cornell box's flat one-sided walls (the receiver pass's
    // vertices): a two-sided rectangle, seen from both sides; a one-sided
    // one facing away from the camera, whose back scatters nothing; a
    // textured one and a sphere, which the pass leaves to
    // `Scene::interaction`. All of them meet in one batch.
    let path = scaled_cornell(1.0);
    let mut text = std::fs::read_to_string(&path).expect("the scratch scene");
    let checker = crate_path("scenes/textures/checker.png");
    text.push_str(&format!(
        "\n[materials.both]\nreflectance = [0.6, 0.5, 0.4]\ntwo_sided = true\n\
         [materials.checker]\nreflectance = {checker:?}\n\
         [[shape]]\nname = \"two-sided\"\ntype = \"rectangle\"\nmaterial = \"both\"\n\
         transform = {{ scale = 0.3, rotate = {{ axis = [0, 1, 0], degrees = 70 }}, translate = [-0.4, -0.3, 0.2] }}\n\
         [[shape]]\nname = \"away\"\ntype = \"rectangle\"\nmaterial = \"white\"\n\
         transform = {{ scale = 0.25, rotate = {{ axis = [0, 1, 0], degrees = 180 }}, translate = [0.45, 0.4, 0.3] }}\n\
         [[shape]]\nname = \"textured\"\ntype = \"rectangle\"\nmaterial = \"checker\"\n\
         transform = {{ scale = 0.3, rotate = {{ axis = [1, 0, 0], degrees = -30 }}, translate = [0.3, -0.5, -0.3] }}\n\
         [[shape]]\nname = \"ball\"\ntype = \"sphere\"\nradius = 0.2\nmaterial = \"white\"\n\
         transform = {{ translate = [0, 0.3, -0.2] }}\n"
    ));
    std::fs::write(&path, text).expect("the scratch scene");
    let scene = path.to_str().expect("a UTF-8 path");
    for accel in backends() {
        for sampler in ["independent", "qmc"] {
            let overrides = [
                ("accel", accel),
                ("sampler", sampler),
                ("resolution", "48x40"),
            ];
            let film = assert_drivers_agree(scene, &overrides);
            assert!(film.iter().any(|&b| f32::from_bits(b) > 0.1));
        }
    }
    std::fs::remove_file(&path).expect("the scratch scene");
}

#[test]
fn batches_longer_than_the_lane_limit_split_in_sample_order() {
    // One tile's pass of 16x16 pixels x 8 spp is 2048 samples: two batches.
    const { assert!(16 * 16 * 8 > MAX_BATCH_LANES) };
    for accel in backends() {
        let overrides = [
            ("accel", accel),
            ("resolution", "20x18"),
            ("spp", "16"),
            ("pass_spp", "8"),
            ("sampler", "qmc"),
        ];
        assert_drivers_agree("scenes/cornell.toml", &overrides);
    }
}

#[test]
fn the_comparison_sees_a_change_of_one_sample_per_batch() {
    // Negative control: a batched driver whose first lane of each batch is
    // off by 1e-3 gives a different film than the scalar driver.
    let overrides = [("accel", "bvh"), ("resolution", "32x32")];
    let (scalar, _) = render("scenes/cornell.toml", &overrides, &SCALAR);
    let nudged = Driver {
        batched: true,
        nudge: true,
    };
    let (batched, _) = render("scenes/cornell.toml", &overrides, &nudged);
    let differing = scalar.iter().zip(&batched).filter(|(a, b)| a != b).count();
    assert!(differing > 0, "a changed sample went unseen");
}

#[test]
fn another_seed_changes_the_film() {
    // Negative control: another seed changes the film, so equal films mean
    // equal samples.
    let (a, _) = render("scenes/cornell.toml", &[("accel", "bvh")], &BATCHED);
    let (b, _) = render(
        "scenes/cornell.toml",
        &[("accel", "bvh"), ("seed", "4")],
        &BATCHED,
    );
    assert_ne!(a, b);
}

#[test]
fn the_path_tracer_batches_with_embree_only() {
    for accel in backends() {
        let (_, built) = ember::render::prepare_scene(
            &crate_path("scenes/cornell.toml"),
            &[("accel".to_string(), accel.to_string())],
            &mut ember::scene::Warnings::new(),
        )
        .expect("scene");
        assert_eq!(
            PathTracer.batches(built.as_ref()),
            accel == "embree",
            "{accel}"
        );
    }
}
