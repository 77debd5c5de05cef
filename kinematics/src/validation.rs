//! Checks of a wingbeat against the seed's claims: vertical force as a fraction of the fly's
//! weight, mean angle of attack per half stroke, and the non-dimensional force/moment
//! increments ΔF*, ΔM* on the six stroke-plane axes relative to a reference (global) wingbeat.
//!
//! All loads are quasi-steady ([`crate::quasi_steady`]), body stationary, in stroke-plane
//! coordinates. "Vertical" is `−z` of the stroke-plane frame: the seed's stationary runs have
//! the stroke plane horizontal.

use nalgebra::Vector3;

use crate::frames::{angle_of_attack, wing_pose};
use crate::nondim::NondimScales;
use crate::quasi_steady::{BodyMotion, QsModel, WingbeatAverage};
use crate::wingbeat::{PerAngle, PerWing, Stroke, Wing, Wingbeat};

/// Standard gravity (m/s²).
pub const G_M_S2: f64 = 9.81;

/// Angle of attack statistics of one half stroke (rad), at one span station.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StrokeAoa {
    /// Time average of the geometric angle of attack `α ∈ [0, π]` (rad).
    pub mean_rad: f64,
    /// Average weighted by `U²` (the translational force weighting) (rad).
    pub speed_weighted_mean_rad: f64,
    /// Value at mid-stroke (Legendre coordinate x = 0) (rad).
    pub mid_stroke_rad: f64,
    /// Time average of the chord's inclination to the stroke plane from η alone:
    /// `π − η` in the downstroke, `η` in the upstroke (ignores φ̇/θ̇ direction changes) (rad).
    pub eta_based_mean_rad: f64,
}

/// Angle of attack per half stroke.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AoaReport {
    /// Span station used, distance from the joint (m).
    pub radius_m: f64,
    /// Downstroke.
    pub down: StrokeAoa,
    /// Upstroke.
    pub up: StrokeAoa,
}

/// Angle of attack of `wing` of `wb` per half stroke at span station `radius_m` (m from the
/// joint; `None`: the radius of the second moment of area `r₀ + r̂₂R`), body stationary,
/// from `n` samples per wingbeat.
pub fn angle_of_attack_per_stroke(
    model: &QsModel,
    wb: &Wingbeat,
    wing: Wing,
    n: usize,
    radius_m: Option<f64>,
) -> AoaReport {
    let pf = &model.config().planform;
    let r = radius_m.unwrap_or(pf.root_offset_m + pf.r_hat(2) * pf.length_m);
    // Per stroke: Σα, Σα·U², ΣU², count, Σ(η-based inclination).
    let mut acc = [[0.0f64; 5]; 2];
    for i in 0..n {
        let t = i as f64 / (n as f64 * wb.frequency_hz);
        let (stroke, _, _) = wb.domain(t);
        let state = wb.wing_state(wing, t);
        let pose = wing_pose(wing, &state);
        let span = pose.span_axis();
        let u = pose.angular_velocity.cross(&(span * r));
        let a = angle_of_attack(&u, &pose.chord_axis(), &span);
        let u2 = (u - span * u.dot(&span)).norm_squared();
        let k = usize::from(stroke == Stroke::Up);
        acc[k][0] += a;
        acc[k][1] += a * u2;
        acc[k][2] += u2;
        acc[k][3] += 1.0;
        acc[k][4] += if k == 0 {
            std::f64::consts::PI - state.rotation[0]
        } else {
            state.rotation[0]
        };
    }
    let mid = |s: Stroke| {
        let state = PerAngle::from_fn(|a| wb.angle_in_stroke(wing, a, s, 0.0));
        let pose = wing_pose(wing, &state);
        let u = pose.angular_velocity.cross(&(pose.span_axis() * r));
        angle_of_attack(&u, &pose.chord_axis(), &pose.span_axis())
    };
    let stat = |k: usize, s: Stroke| StrokeAoa {
        mean_rad: if acc[k][3] > 0.0 {
            acc[k][0] / acc[k][3]
        } else {
            f64::NAN
        },
        speed_weighted_mean_rad: if acc[k][2] > 0.0 {
            acc[k][1] / acc[k][2]
        } else {
            f64::NAN
        },
        mid_stroke_rad: mid(s),
        eta_based_mean_rad: if acc[k][3] > 0.0 {
            acc[k][4] / acc[k][3]
        } else {
            f64::NAN
        },
    };
    AoaReport {
        radius_m: r,
        down: stat(0, Stroke::Down),
        up: stat(1, Stroke::Up),
    }
}

/// Quasi-steady summary of one wingbeat, body stationary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WingbeatReport {
    /// Wingbeat-averaged loads (stroke-plane coordinates, about the reference point).
    pub average: WingbeatAverage,
    /// Weight `m g` used (N).
    pub weight_n: f64,
    /// Mean vertical force (`−F_z`, translational + rotational) over the weight (–).
    pub vertical_fraction_of_weight: f64,
    /// Same, translational force only (–).
    pub vertical_fraction_translational: f64,
    /// Angle of attack per wing and half stroke at the radius of the second moment of area.
    pub aoa: PerWing<AoaReport>,
}

/// Summary of `wb` with `n` samples per wingbeat for a fly of mass `mass_kg` (kg).
pub fn wingbeat_report(model: &QsModel, wb: &Wingbeat, n: usize, mass_kg: f64) -> WingbeatReport {
    let average = model.wingbeat_average(wb, n, &BodyMotion::STATIONARY);
    let weight_n = mass_kg * G_M_S2;
    WingbeatReport {
        average,
        weight_n,
        vertical_fraction_of_weight: -average.total().force_n.z / weight_n,
        vertical_fraction_translational: -average.total_translational().force_n.z / weight_n,
        aoa: PerWing::from_fn(|w| angle_of_attack_per_stroke(model, wb, w, n, None)),
    }
}

/// `[ΔF*x, ΔF*y, ΔF*z, ΔM*x, ΔM*y, ΔM*z]` of `maneuver` relative to `reference` (seed units,
/// §9.1; see [`crate::nondim`]), body stationary, wingbeat averages over `n` samples,
/// translational + rotational loads.
pub fn delta_star(
    model: &QsModel,
    maneuver: &Wingbeat,
    reference: &Wingbeat,
    n: usize,
    scales: &NondimScales,
) -> [f64; 6] {
    let m = model
        .wingbeat_average(maneuver, n, &BodyMotion::STATIONARY)
        .total();
    let r = model
        .wingbeat_average(reference, n, &BodyMotion::STATIONARY)
        .total();
    scales.star6(&(m - r))
}

/// Mean force of a wingbeat (N), stroke-plane coordinates; convenience for reports.
pub fn mean_force_n(model: &QsModel, wb: &Wingbeat, n: usize) -> Vector3<f64> {
    model
        .wingbeat_average(wb, n, &BodyMotion::STATIONARY)
        .total()
        .force_n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planform::FLY_MASS_KG;
    use crate::quasi_steady::{QsConfig, RotationalRate};

    fn global() -> Wingbeat {
        let wb = crate::seed::global_wingbeat();
        crate::fit::periodic_closure(&wb).unwrap_or(wb)
    }

    #[test]
    fn global_wingbeat_supports_most_of_the_weight() {
        let model = QsModel::new(QsConfig::fly_horizontal_stroke_plane()).unwrap();
        let wb = global();
        let rep = wingbeat_report(&model, &wb, 1000, FLY_MASS_KG);
        let mut c = QsConfig::fly_horizontal_stroke_plane();
        c.rotational_rate = RotationalRate::SpanwiseAngularVelocity;
        let rep2 = wingbeat_report(&QsModel::new(c).unwrap(), &wb, 1000, FLY_MASS_KG);
        let mut c = QsConfig::fly_horizontal_stroke_plane();
        c.rotational_rate = RotationalRate::AngleOfAttackRate;
        let rep3 = wingbeat_report(&QsModel::new(c).unwrap(), &wb, 1000, FLY_MASS_KG);
        let a = rep.aoa.right;
        println!(
            "global wingbeat: vertical/weight total {:.3} (spanwise-rate variant {:.3}, α̇ model {:.3}), translational {:.3}; \
             mean force {:?} N; AoA at r2 = {:.3} mm: down mean {:.1}° U²-weighted {:.1}° mid {:.1}° eta-based {:.1}°, \
             up mean {:.1}° U²-weighted {:.1}° mid {:.1}° eta-based {:.1}°",
            rep.vertical_fraction_of_weight,
            rep2.vertical_fraction_of_weight,
            rep3.vertical_fraction_of_weight,
            rep.vertical_fraction_translational,
            rep.average.total().force_n.as_slice(),
            a.radius_m * 1e3,
            a.down.mean_rad.to_degrees(),
            a.down.speed_weighted_mean_rad.to_degrees(),
            a.down.mid_stroke_rad.to_degrees(),
            a.down.eta_based_mean_rad.to_degrees(),
            a.up.mean_rad.to_degrees(),
            a.up.speed_weighted_mean_rad.to_degrees(),
            a.up.mid_stroke_rad.to_degrees(),
            a.up.eta_based_mean_rad.to_degrees(),
        );
        // Measured 1.10 (η̇ rate), 0.97 (spanwise rate), 1.01 (translational only); the seed
        // reports 80–95 % for per-fly average wingbeats with its erroneous α̇ model (§7.4),
        // which gives 0.86 here: inside the seed's range, like with like.
        assert!(rep.vertical_fraction_of_weight > 0.9 && rep.vertical_fraction_of_weight < 1.25);
        let alpha_dot = rep3.vertical_fraction_of_weight;
        assert!((alpha_dot - 0.86).abs() < 0.01, "α̇ model {alpha_dot}");
        assert_eq!(
            rep3.vertical_fraction_translational,
            rep.vertical_fraction_translational
        );
        assert!(
            rep.vertical_fraction_translational > 0.85
                && rep.vertical_fraction_translational < 1.15
        );
        // η-based inclination ≈ 54° / 45° (INDEX.md); the flow-based mean ≈ 50° / 47° (the seed
        // says "around 50° / 40°", §8).
        let d = a.down.eta_based_mean_rad.to_degrees();
        let u = a.up.eta_based_mean_rad.to_degrees();
        assert!((d - 54.0).abs() < 3.0, "down η-based AoA {d}");
        assert!((u - 45.0).abs() < 3.0, "up η-based AoA {u}");
        let d = a.down.mean_rad.to_degrees();
        assert!((d - 50.0).abs() < 5.0, "down AoA {d}");
        // The global wingbeat is symmetric: no lateral force, roll or yaw moment.
        let t = rep.average.total();
        assert!(t.force_n.y.abs() < 1e-9 * t.force_n.norm());
        assert!(t.moment_nm.x.abs() < 1e-9 * t.force_n.norm() * 3e-3);
        assert!(t.moment_nm.z.abs() < 1e-9 * t.force_n.norm() * 3e-3);
    }

    #[test]
    fn delta_star_of_itself_is_zero_and_swap_flips_lateral() {
        let model = QsModel::new(QsConfig::fly_horizontal_stroke_plane()).unwrap();
        let g = global();
        let s = NondimScales::fly(g.frequency_hz);
        let z = delta_star(&model, &g, &g, 200, &s);
        assert!(z.iter().all(|v| *v == 0.0));
        let mut m = g.clone();
        m.wings.right.rotation.down[0] += 0.1;
        let a = delta_star(&model, &m, &g, 200, &s);
        let b = delta_star(&model, &m.swapped(), &g, 200, &s);
        for k in 0..6 {
            let sign = if matches!(k, 1 | 3 | 5) { -1.0 } else { 1.0 };
            assert!(
                (a[k] - sign * b[k]).abs() <= 1e-9 * a[k].abs().max(1e-12),
                "axis {k}"
            );
        }
        assert!(a[1].abs() > 0.0 && a[3].abs() > 0.0);
    }

    /// The Appendix E maneuvers (with the model's Appendix D substitutions) at half their
    /// F*max reproduce their own target on their axis, with the right sign and roughly the
    /// right size. This also fixes the seed's units: with M in N·m instead of N·mm the moment
    /// ratios would be 10³ off.
    #[test]
    fn appendix_e_maneuvers_reproduce_their_target() {
        use crate::maneuver::{
            Axis, GenerateOptions, Maneuver, ManeuverModel, ManeuverRequest, Strength,
        };
        let model = QsModel::new(QsConfig::fly_horizontal_stroke_plane()).unwrap();
        let g = global();
        let mm = ManeuverModel::seed_default();
        let scales = NondimScales::fly(g.frequency_hz);
        let opts = GenerateOptions {
            limits: None,
            ..GenerateOptions::default()
        };
        for m in Maneuver::ALL {
            let req = ManeuverRequest::single(m, Strength::FractionOfMax(0.5));
            let gm = mm.generate(&req, &opts).unwrap();
            let d = delta_star(&model, &gm.wingbeat, &g, 400, &scales);
            let ax = match m.axis() {
                Axis::ForceX => 0,
                Axis::ForceY => 1,
                Axis::ForceZ => 2,
                Axis::MomentX => 3,
                Axis::MomentY => 4,
                Axis::MomentZ => 5,
            };
            let ratio = d[ax] / gm.requested[0].1;
            println!("{}: ΔF*/target = {ratio:.2}", m.name());
            assert!(ratio > 0.25 && ratio < 1.5, "{}: ratio {ratio}", m.name());
        }
    }
}
