use super::*;

/// splitmix64 noise, seeded: the same every run.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Roughly normal (sum of uniforms), mean 0, deviation `sigma`.
    fn normal(&mut self, sigma: f64) -> f64 {
        ((0..12).map(|_| self.unit()).sum::<f64>() - 6.0) * sigma
    }
}

fn close(a: DAffine3, b: DAffine3, tol: f64) -> bool {
    let d = a.matrix3 - b.matrix3;
    let m = [d.x_axis, d.y_axis, d.z_axis].iter().map(|c| c.abs().max_element()).fold(0.0, f64::max);
    m <= tol && (a.translation - b.translation).abs().max_element() <= tol * 1e6
}

/// A skewed, non-uniformly scaled, rotated and shifted map onto UTM-sized coordinates.
fn known() -> DAffine3 {
    let skew =
        DMat3::from_cols(DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.2, 1.0, 0.0), DVec3::new(0.0, -0.1, 1.0));
    let scale = DMat3::from_diagonal(DVec3::new(0.3048, 0.5, 2.0));
    let rot = DMat3::from_quat(DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7));
    DAffine3::from_mat3_translation(rot * scale * skew, DVec3::new(477_971.0, 6_771_696.0, 226.0))
}

#[test]
fn a_four_point_frame_recovers_a_skewed_scaled_rotated_map() {
    let t = known();
    let inv = t.inverse();
    let local = |g: DVec3| inv.transform_point3(g).to_array();
    let f = Frame { origin: local(DVec3::ZERO), x: local(DVec3::X), y: local(DVec3::Y), z: local(DVec3::Z) };
    let got = frame(&f).unwrap();
    // The global origin is ~7e6 local units away from the data: its unit segments keep
    // about 9 digits, so the placement is good to a few millimetres (UTM metres).
    assert!(close(got, t, 1e-8), "{got:?} vs {t:?}");
    let p = DVec3::new(12.5, -3.0, 40.0);
    assert!((got.transform_point3(p) - t.transform_point3(p)).length() < 5e-3);
    // Near the origin the frame is exact to rounding.
    let near = DAffine3::from_mat3_translation(t.matrix3, DVec3::new(10.0, -20.0, 5.0));
    let inv = near.inverse();
    let local = |g: DVec3| inv.transform_point3(g).to_array();
    let f = Frame { origin: local(DVec3::ZERO), x: local(DVec3::X), y: local(DVec3::Y), z: local(DVec3::Z) };
    let got = frame(&f).unwrap();
    assert!((got.transform_point3(p) - near.transform_point3(p)).length() < 1e-9);
    // 2D data (local z = 0) on a vertical section at global y = 100: local (x, y) is
    // global (x, z).
    let f =
        Frame { origin: [0.0, 0.0, 100.0], x: [1.0, 0.0, 100.0], y: [0.0, 0.0, 99.0], z: [0.0, 1.0, 100.0] };
    let m = frame(&f).unwrap();
    assert_eq!(m.transform_point3(DVec3::new(5.0, 7.0, 0.0)), DVec3::new(5.0, 100.0, 7.0));
    // A flat frame is refused.
    let flat = Frame { origin: [0.0; 3], x: [1.0, 0.0, 0.0], y: [0.0, 1.0, 0.0], z: [1.0, 1.0, 0.0] };
    assert!(frame(&flat).unwrap_err().message.contains("lie in one plane"));
}

fn pairs_of(t: DAffine3, rng: &mut Rng, n: usize, noise: f64) -> Vec<Pair> {
    (0..n)
        .map(|_| {
            let local = DVec3::new(rng.unit() * 300.0, rng.unit() * 200.0, rng.unit() * 80.0);
            let g = t.transform_point3(local);
            let global = g + DVec3::new(rng.normal(noise), rng.normal(noise), rng.normal(noise));
            Pair { local: local.to_array(), global: global.to_array() }
        })
        .collect()
}

#[test]
fn noisy_reference_pairs_recover_a_similarity() {
    let rot = DMat3::from_quat(DQuat::from_axis_angle(DVec3::new(0.3, -0.2, 1.0).normalize(), 2.1));
    let t = DAffine3::from_mat3_translation(rot * 1.25, DVec3::new(480_000.0, 6_770_000.0, 300.0));
    let mut rng = Rng(7);
    // Exact pairs: exact transform.
    let exact = pairs_of(t, &mut rng, 3, 0.0);
    let got = similarity(&exact).unwrap();
    assert!(close(got, t, 1e-9), "{got:?}");
    // 12 pairs with 5 cm noise: within a few mm of scale and a few cm of position.
    let noisy = pairs_of(t, &mut rng, 12, 0.05);
    let f = fit(&Registration::Pairs { pairs: noisy.clone(), model: Model::Similarity }).unwrap();
    assert_eq!(f.kind, Kind::Similarity);
    let scale = f.transform.matrix3.x_axis.length();
    assert!((scale - 1.25).abs() < 5e-4, "scale {scale}");
    let angle =
        DQuat::from_mat3(&(f.transform.matrix3 * (1.0 / scale))).angle_between(DQuat::from_mat3(&rot));
    assert!(angle < 1e-3, "rotation off by {angle} rad");
    let probe = DVec3::new(150.0, 100.0, 40.0);
    assert!((f.transform.transform_point3(probe) - t.transform_point3(probe)).length() < 0.1);
    // The residuals are the noise: an rms near 0.05 * sqrt(3).
    assert!(f.rms() > 0.03 && f.rms() < 0.15, "rms {}", f.rms());
    assert!(f.max() >= f.rms());
    // Collinear local points are refused.
    let line: Vec<Pair> = (0..4)
        .map(|i| Pair { local: [i as f64, 2.0 * i as f64, 0.0], global: [0.0, 0.0, i as f64] })
        .collect();
    assert!(similarity(&line).unwrap_err().message.contains("one line"));
}

#[test]
fn noisy_reference_pairs_recover_an_affine_map() {
    let t = known();
    let mut rng = Rng(11);
    let exact = pairs_of(t, &mut rng, 4, 0.0);
    assert!(close(affine(&exact).unwrap(), t, 1e-9));
    let noisy = pairs_of(t, &mut rng, 40, 0.02);
    let f = fit(&Registration::Pairs { pairs: noisy, model: Model::Auto }).unwrap();
    assert_eq!(f.kind, Kind::Affine, "4+ non-coplanar pairs give the full relation");
    for probe in [DVec3::ZERO, DVec3::new(300.0, 200.0, 80.0), DVec3::new(100.0, 50.0, 10.0)] {
        let d = (f.transform.transform_point3(probe) - t.transform_point3(probe)).length();
        assert!(d < 0.05, "{probe}: off by {d}");
    }
    assert!(f.rms() < 0.06, "rms {}", f.rms());
    // Coplanar pairs: auto falls back to a similarity, affine is refused.
    let flat: Vec<Pair> = pairs_of(DAffine3::IDENTITY, &mut rng, 6, 0.0)
        .into_iter()
        .map(|p| Pair { local: [p.local[0], p.local[1], 0.0], global: [p.global[0], p.global[1], 0.0] })
        .collect();
    assert!(affine(&flat).unwrap_err().message.contains("one plane"));
    assert_eq!(fit(&Registration::Pairs { pairs: flat, model: Model::Auto }).unwrap().kind, Kind::Similarity);
    assert!(affine(&exact[..3]).unwrap_err().message.contains("needs at least 4"));
}

#[test]
fn a_mirroring_map_keeps_the_faces_sides() {
    // Surpac's northing-before-easting read as x-before-y is a mirror: swap x and y back.
    let swap = Frame { origin: [0.0; 3], x: [0.0, 1.0, 0.0], y: [1.0, 0.0, 0.0], z: [0.0, 0.0, 1.0] };
    let t = frame(&swap).unwrap();
    let mut s = Survey {
        vertices: vec![DVec3::ZERO, DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 0.0, 0.0)],
        triangles: vec![[0, 1, 2]],
        ..Survey::default()
    };
    // Seen from +z the input triangle is clockwise; mirrored and reversed it is
    // counter-clockwise: the normal still points up.
    apply(&mut s, &t);
    assert_eq!(s.vertices[1], DVec3::X);
    assert_eq!(s.triangles, [[0, 2, 1]]);
    let [a, b, c] = s.triangles[0].map(|i| s.vertices[i as usize]);
    assert!((b - a).cross(c - a).z < 0.0, "the face keeps pointing down, as it did");
}

#[test]
fn registration_round_trips_through_serde() {
    #[derive(Serialize, Deserialize, PartialEq, Debug)]
    struct Input {
        registration: Registration,
    }
    for registration in [
        Registration::Pairs {
            pairs: vec![Pair { local: [1.0, 2.0, 3.0], global: [4.0, 5.0, 6.5] }],
            model: Model::Affine,
        },
        Registration::Frame(Frame {
            origin: [0.0; 3],
            x: [1.0, 0.0, 0.0],
            y: [0.0, 1.0, 0.0],
            z: [0.0, 0.0, 2.0],
        }),
    ] {
        let i = Input { registration };
        let text = toml::to_string(&i).unwrap();
        assert_eq!(toml::from_str::<Input>(&text).unwrap(), i, "{text}");
    }
    let text = "[registration.pairs]\npairs = [{ local = [0, 0, 0], global = [1, 1, 1] }]\n";
    let i: Input = toml::from_str(text).unwrap();
    assert!(
        matches!(i.registration, Registration::Pairs { model: Model::Auto, .. }),
        "model defaults to auto"
    );
    let id = Registration::Frame(Frame {
        origin: [0.0; 3],
        x: [1.0, 0.0, 0.0],
        y: [0.0, 1.0, 0.0],
        z: [0.0, 0.0, 1.0],
    });
    assert!(fit(&id).unwrap().transform.abs_diff_eq(DAffine3::IDENTITY, 0.0));
}
