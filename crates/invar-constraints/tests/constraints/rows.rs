//! The constraint sets' hand-written rows against automatic differentiation of the same h(p).

use invar_constraints::{BoxCosineFloor, CylinderSector, Gamma, PositionConstraint, position_row};
use invar_supervisor::Row;
use num_dual::DualNum;
use proptest::prelude::*;

fn sector() -> CylinderSector {
    CylinderSector {
        center: [0.01, -0.02],
        x1_min: 0.05,
        x2_min: 0.04,
        z_min: 0.2,
        z_max: 0.6,
        r_min: 0.25,
        r_max: 0.55,
        gamma: Gamma::All(-10.0),
    }
}

fn floor() -> BoxCosineFloor {
    BoxCosineFloor {
        x1_min: 0.3,
        x1_max: 0.6,
        x2_min: -0.15,
        x2_max: 0.15,
        x3_max: 0.6,
        floor: 0.3,
        mu: 0.01,
        nu: 0.015,
        omega1: 20.0,
        omega2: 15.0,
        gamma: Gamma::All(-40.0),
    }
}

/// Row `k` of the sector, as the constraint author would write it.
struct SectorRow(CylinderSector, usize);
impl PositionConstraint for SectorRow {
    fn h<D: DualNum<Primitive = f64> + Copy>(&self, p: [D; 3]) -> D {
        let s = &self.0;
        let [x, y, z] = p;
        let dx = x - s.center[0];
        let dy = y - s.center[1];
        let r2 = dx * dx + dy * dy;
        match self.1 {
            0 => -x + s.x1_min,
            1 => -y + s.x2_min,
            2 => z - s.z_max,
            3 => -z + s.z_min,
            4 => -r2 + s.r_min * s.r_min,
            _ => r2 - s.r_max * s.r_max,
        }
    }
}

struct FloorRow(BoxCosineFloor, usize);
impl PositionConstraint for FloorRow {
    fn h<D: DualNum<Primitive = f64> + Copy>(&self, p: [D; 3]) -> D {
        let b = &self.0;
        let [x, y, z] = p;
        match self.1 {
            0 => -x + b.x1_min,
            1 => x - b.x1_max,
            2 => -y + b.x2_min,
            3 => y - b.x2_max,
            4 => z - b.x3_max,
            _ => -z + b.floor + ((x - b.x1_min) * b.omega1).cos() * b.mu + ((y - b.x2_min) * b.omega2).cos() * b.nu,
        }
    }
}

fn same(hand: &Row, auto: &Row) {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
    assert!(
        close(hand.y[0], auto.y[0]) && close(hand.y[1], auto.y[1]),
        "{hand:?} vs {auto:?}"
    );
    assert!(close(hand.b, auto.b));
    for i in 0..3 {
        assert!(close(hand.a[i], auto.a[i]));
        let (h, a) = (hand.double_integrator.unwrap(), auto.double_integrator.unwrap());
        for j in 0..3 {
            assert!(close(h.hessian[i][j], a.hessian[i][j]));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: proptest::test_runner::RngSeed::Fixed(0x1_4A7A), ..ProptestConfig::default() })]

    #[test]
    fn sector_rows_match_autodiff(p in proptest::array::uniform3(-0.7..0.7f64), v in proptest::array::uniform3(-2.0..2.0f64)) {
        let s = sector();
        let g = s.validate().unwrap();
        let mut rows = [Row::new1(0.0, &[0.0], 0.0); 6];
        s.rows(&g, p, v, &mut rows);
        for (k, row) in rows.iter().enumerate() {
            same(row, &position_row(&SectorRow(s.clone(), k), p, v, g[k]));
        }
    }

    #[test]
    fn floor_rows_match_autodiff(p in proptest::array::uniform3(-0.7..0.7f64), v in proptest::array::uniform3(-2.0..2.0f64)) {
        let b = floor();
        let g = b.validate().unwrap();
        let mut rows = [Row::new1(0.0, &[0.0], 0.0); 6];
        b.rows(&g, p, v, &mut rows);
        for (k, row) in rows.iter().enumerate() {
            same(row, &position_row(&FloorRow(b.clone(), k), p, v, g[k]));
        }
    }
}

#[test]
fn bad_parameters_name_the_key() {
    let mut s = sector();
    s.r_min = 0.6;
    assert_eq!(s.validate().unwrap_err().parameter, "r_min");
    let mut s = sector();
    s.gamma = Gamma::PerRow(vec![-1.0; 5]);
    assert!(s.validate().unwrap_err().to_string().contains("6 values"));
    let mut s = sector();
    s.gamma = Gamma::All(3.0);
    assert_eq!(s.validate().unwrap_err().parameter, "gamma");
    let mut b = floor();
    b.floor = 0.59;
    assert_eq!(b.validate().unwrap_err().parameter, "floor");
}

#[test]
fn joint_limit_rows_predict_the_joint_motion() {
    use invar_constraints::JointLimits;
    // q̈ = J⁻¹(u − J̇q̇): with J⁻¹ and J⁻¹J̇q̇ given, the rows' y⁽ʳ⁾ = b + aᵀu must equal ±q̈ᵢ
    // (position rows) and ±q̈ᵢ (velocity rows) for any u.
    let jinv = [[1.0, 0.2, -0.3], [0.1, 2.0, 0.5], [-0.4, 0.3, 1.5]];
    let bias = [0.3, -0.2, 0.1];
    let (q, qd) = ([0.5, -1.0, 2.0], [0.3, -0.4, 0.2]);
    let set = JointLimits {
        margin: 0.05,
        gamma: -20.0,
        velocity_scale: 0.5,
    };
    set.validate().unwrap();
    let mut rows = [Row::new1(0.0, &[0.0], 0.0); 12];
    let gain: [[f64; invar_supervisor::MAX_INPUTS]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|c| if c < 3 { jinv[i][c] } else { 0.0 }));
    let drift = bias.map(|b| -b);
    set.rows(
        &q,
        &qd,
        &gain,
        &drift,
        &[-1.0; 3],
        &[1.0, 1.0, 2.5],
        &[8.0; 3],
        false,
        &mut rows,
    );
    let u = [1.5, -2.0, 0.7];
    for i in 0..3 {
        let qdd: f64 = (0..3).map(|c| jinv[i][c] * (u[c] - 0.0)).sum::<f64>() - bias[i];
        assert!((rows[4 * i].output_rate(&u) - qdd).abs() < 1e-12);
        assert!((rows[4 * i + 1].output_rate(&u) + qdd).abs() < 1e-12);
        assert!((rows[4 * i + 2].output_rate(&u) - qdd).abs() < 1e-12);
        assert!((rows[4 * i + 3].output_rate(&u) + qdd).abs() < 1e-12);
        // Outputs: q − (upper − margin), (lower + margin) − q, ±q̇ − 0.5·8.
        assert!((rows[4 * i].y[0] - (q[i] - ([1.0, 1.0, 2.5][i] - 0.05))).abs() < 1e-15);
        assert!((rows[4 * i + 1].y[0] - (-0.95 - q[i])).abs() < 1e-15);
        assert!((rows[4 * i + 2].y[0] - (qd[i] - 4.0)).abs() < 1e-15);
    }
    // q₂ = 2.0 > upper − margin = 2.45? no; q₀ = 0.5 inside; q₁ = −1.0 below lower + margin.
    assert!(rows[4].y[0] < 0.0 && rows[5].y[0] > 0.0);
    // On the joints (q̈ = u): gains eᵢ, no drift; the position rows predict exactly (zero Hessian).
    let eye: [[f64; invar_supervisor::MAX_INPUTS]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|c| f64::from(u8::from(c == i))));
    set.rows(
        &q,
        &qd,
        &eye,
        &[0.0; 3],
        &[-1.0; 3],
        &[1.0, 1.0, 2.5],
        &[8.0; 3],
        true,
        &mut rows,
    );
    for i in 0..3 {
        assert!((rows[4 * i].output_rate(&u) - u[i]).abs() < 1e-15);
        assert!((rows[4 * i + 1].output_rate(&u) + u[i]).abs() < 1e-15);
        assert!((rows[4 * i + 1].y[1] + qd[i]).abs() < 1e-15);
        assert!(rows[4 * i].double_integrator.is_some());
        assert!((rows[4 * i + 2].output_rate(&u) - u[i]).abs() < 1e-15);
    }
    assert!(
        JointLimits {
            margin: -1.0,
            gamma: -1.0,
            velocity_scale: 1.0
        }
        .validate()
        .is_err()
    );
}
