//! Every drawn surface lies on its own row's boundary and inside every other row.

use invar_constraints::{BoxCosineFloor, CylinderSector, Gamma, Mesh};
use invar_supervisor::Row;

fn area(m: &Mesh) -> f64 {
    m.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.vertices[i as usize]);
            let (u, v) = (
                [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
            );
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
        })
        .sum()
}

/// Checks vertex k of surface i: y_i = 0 and y_j ≤ 0 (in the rows' own units).
fn check(surfaces: &[Mesh; 6], y: impl Fn([f64; 3]) -> [f64; 6], names: &[&str]) {
    for (i, m) in surfaces.iter().enumerate() {
        assert!(area(m) > 1e-4, "{} has area {}", names[i], area(m));
        assert_eq!(m.vertices.len(), m.normals.len());
        for p in &m.vertices {
            let ys = y(*p);
            assert!(ys[i].abs() < 1e-12, "{}: y = {} at {p:?}", names[i], ys[i]);
            for (j, yj) in ys.iter().enumerate() {
                assert!(*yj < 1e-12, "{} vertex {p:?} violates {} by {yj}", names[i], names[j]);
            }
        }
    }
}

/// The trajectory scene's sector around `center`.
fn sector(center: [f64; 2]) -> CylinderSector {
    CylinderSector {
        center,
        x1_min: 0.05,
        x2_min: 0.05,
        z_min: 0.30,
        z_max: 0.60,
        r_min: 0.30,
        r_max: 0.52,
        gamma: Gamma::All(-10.0),
    }
}

#[test]
fn sector_walls_bound_the_sector() {
    for center in [[0.0, 0.0], [0.01, -0.02]] {
        let s = sector(center);
        check(&s.surfaces(), |p| s.violations_m(p), &CylinderSector::NAMES);
        // The walls are the whole boundary: their areas add up to the sector's surface.
        let th = |r: f64| (0.05 / r).acos() - (0.05 / r).asin();
        let annulus: f64 = (0..2000)
            .map(|k| {
                let r = 0.30 + 0.22 * (k as f64 + 0.5) / 2000.0;
                r * th(r) * 0.22 / 2000.0
            })
            .sum();
        if center == [0.0, 0.0] {
            let m = s.surfaces();
            assert!(
                (area(&m[2]) - annulus).abs() < 0.01 * annulus,
                "top {} vs {annulus}",
                area(&m[2])
            );
            let outer = 0.52 * th(0.52) * 0.30;
            assert!(
                (area(&m[5]) - outer).abs() < 0.01 * outer,
                "outer {} vs {outer}",
                area(&m[5])
            );
        }
    }
}

fn paper_box() -> BoxCosineFloor {
    BoxCosineFloor {
        x1_min: 0.34,
        x1_max: 0.50,
        x2_min: 0.04,
        x2_max: 0.20,
        x3_max: 0.45,
        floor: 0.30,
        mu: 0.008,
        nu: 0.008,
        omega1: 41.89,
        omega2: 41.89,
        gamma: Gamma::All(-40.0),
    }
}

#[test]
fn box_walls_and_floor_bound_the_box() {
    let b = paper_box();
    let gamma = b.validate().unwrap();
    let y = |p: [f64; 3]| {
        let mut rows = [Row::new1(0.0, &[0.0], 0.0); 6];
        b.rows(&gamma, p, [0.0; 3], &mut rows);
        rows.map(|r| r.y[0])
    };
    check(&b.surfaces(), y, &BoxCosineFloor::NAMES);
}

#[test]
fn the_sectors_row_scales_give_its_exact_distances_even_on_the_axis() {
    use invar_constraints::PositionSet;
    let s = sector([0.01, -0.02]);
    let gamma = s.checked_gamma().unwrap();
    let mut rows = [Row::new1(0.0, &[0.0], 0.0); 6];
    // From the axis itself (where 1/‖∇h‖ = 1/(2r) is infinite) out past the outer radius.
    for k in 0..=60 {
        let r = 0.01 * k as f64;
        let p = [s.center[0] + r * 0.6, s.center[1] + r * 0.8, 0.45 + 0.003 * k as f64];
        s.write_rows(&gamma, p, [0.1, 0.0, 0.0], &mut rows);
        let scales = PositionSet::distance_scales(&s, p, &rows);
        let exact = s.violations_m(p);
        for i in 0..6 {
            let d = rows[i].y[0] * scales[i];
            assert!(
                (d - exact[i]).abs() <= 1e-15 * (1.0 + exact[i].abs()) && scales[i].is_finite(),
                "{} at r = {r}: y·scale = {d}, exact {}",
                CylinderSector::NAMES[i],
                exact[i]
            );
        }
    }
}

/// The distance from `p` to the surface x₃ = floor(x₁, x₂) by brute force: the nearest of a
/// grid of surface points around p, refined three times around the best.
fn brute_force_floor_distance(b: &BoxCosineFloor, p: [f64; 3]) -> f64 {
    let (mut c1, mut c2, mut half) = (p[0], p[1], 0.02);
    let mut best = f64::INFINITY;
    for _ in 0..4 {
        let (mut b1, mut b2) = (c1, c2);
        for i in -100..=100 {
            for j in -100..=100 {
                let (u1, u2) = (c1 + half * i as f64 / 100.0, c2 + half * j as f64 / 100.0);
                let d = ((u1 - p[0]).powi(2) + (u2 - p[1]).powi(2) + (b.floor_height(u1, u2) - p[2]).powi(2)).sqrt();
                if d < best {
                    (best, b1, b2) = (d, u1, u2);
                }
            }
        }
        (c1, c2, half) = (b1, b2, half / 50.0);
    }
    best
}

#[test]
fn the_cosine_floors_scale_gives_its_exact_distance() {
    use invar_constraints::PositionSet;
    let b = paper_box();
    let gamma = b.checked_gamma().unwrap();
    let mut rows = [Row::new1(0.0, &[0.0], 0.0); 6];
    let mut worst_first_order = 0.0f64;
    // Points on the slopes of the waves (where ‖∇h‖ is largest), 0.01 to 5 mm below the floor
    // (violations) and above it.
    for k in 0..40 {
        let (x1, x2) = (0.34 + 0.004 * k as f64, 0.04 + 0.0037 * k as f64);
        for depth in [1e-5, 1e-4, 1e-3, 5e-3, -1e-4, -2e-3] {
            let p = [x1, x2, b.floor_height(x1, x2) - depth];
            b.write_rows(&gamma, p, [0.0; 3], &mut rows);
            let scale = PositionSet::distance_scales(&b, p, &rows)[5];
            let y = rows[5].y[0];
            let exact = brute_force_floor_distance(&b, p) * depth.signum();
            let d = y * scale;
            assert!(
                (d - exact).abs() <= 1e-9 + 1e-7 * exact.abs(),
                "at {p:?}: y·scale = {d}, brute force {exact}"
            );
            let g = (rows[5].a[0].powi(2) + rows[5].a[1].powi(2) + 1.0).sqrt();
            worst_first_order = worst_first_order.max(((y / g) - exact).abs() / exact.abs());
        }
    }
    // y/‖∇h‖ errs by O(y κ) relative (κ = μω² = 14 /m): 2.3e-3 at 5 mm on these waves, which
    // the exact scale removes. (y itself, the vertical gap, is up to 10 % above the distance.)
    eprintln!("worst relative error of y/‖∇h‖: {worst_first_order:.3e}");
    assert!(
        worst_first_order > 1e-3,
        "the first-order distance should differ: {worst_first_order}"
    );
}
