//! From a validated scene to the kernel's settings, particles and boundary plugins. The host
//! holds no physics: everything here maps a scene field onto a kernel or plugin parameter.

use cushion_boundaries::{
    ArcFreeSurface, Knot, MirrorPoints, MirrorWalls, Slip, TankFrame, WallMotion,
};
use cushion_kernel::particles::{NewParticle, PhaseId};
use cushion_kernel::settings::{
    Effects, EosClosure, PhaseDensity, PhaseModel, PhaseProperties, PpeSource, StepSettings,
    TimeStep,
};
use cushion_kernel::step::Capacity;
use cushion_kernel::{Aabb, Vector};

use crate::scene::{
    ClosureKind, Effect, MotionLaw, PhaseDensityKind, Scene, Side, SlipKind, SourceKind,
    TimeStepRule,
};

/// A vector of dimension `D` from scene components (validated to have `D`).
pub fn vector<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::<D>::from_fn(|k, _| v.get(k).copied().unwrap_or(0.0))
}

/// Everything the kernel needs to start, for dimension `D`.
pub struct Setup<const D: usize> {
    /// Step settings.
    pub settings: StepSettings<D>,
    /// The initial particles.
    pub particles: Vec<NewParticle<D>>,
    /// The neighbour-search domain (the walls' reach, padded).
    pub domain: Aabb<D>,
    /// Buffer sizes.
    pub capacity: Capacity,
}

/// The kernel settings of `scene` (validated).
pub fn settings<const D: usize>(scene: &Scene) -> StepSettings<D> {
    let l0 = scene.spacing;
    let max_dt = match scene.time_step {
        TimeStepRule::Fixed { dt } => dt,
        TimeStepRule::Courant { max_dt, .. } => max_dt,
    };
    let gravity = if scene.has(Effect::Gravity) {
        vector::<D>(&scene.gravity_vector())
    } else {
        Vector::<D>::zeros()
    };
    let mut s = StepSettings::<D>::water(l0, gravity, max_dt);
    s.phases.clear();
    for p in &scene.phases {
        let model = match p.gas {
            Some(g) => PhaseModel::Polytropic {
                index: g.index,
                reference_pressure: g.reference_pressure,
            },
            None => PhaseModel::Incompressible,
        };
        // Validated: at most MAX_PHASES.
        let _ = s.phases.push(PhaseProperties {
            density: p.density,
            viscosity: p.viscosity,
            model,
        });
    }
    let mut effects = Effects::NONE;
    for (effect, flag) in [
        (Effect::Gravity, Effects::GRAVITY),
        (Effect::Viscosity, Effects::VISCOSITY),
        (Effect::FreeSurface, Effects::FREE_SURFACE),
        (Effect::Shifting, Effects::SHIFTING),
        (Effect::Collision, Effects::COLLISION),
        (Effect::NoTension, Effects::NO_TENSION),
        (Effect::FrameAcceleration, Effects::BODY_FORCE),
    ] {
        if scene.has(effect) {
            effects = effects | flag;
        }
    }
    s.effects = effects;
    s.time_step = match scene.time_step {
        TimeStepRule::Fixed { dt } => TimeStep::Fixed { dt },
        TimeStepRule::Courant { max_dt, courant } => TimeStep::Courant { max_dt, courant },
    };
    let n = &scene.numerics;
    let alpha = n.alpha.unwrap_or(0.01);
    if let Some(source) = n.source {
        s.source = match source {
            SourceKind::Mixed => PpeSource::Mixed { alpha },
            SourceKind::Divergence => PpeSource::Divergence,
            SourceKind::Density => PpeSource::Density,
            SourceKind::RelaxedDensity => PpeSource::RelaxedDensity { alpha },
        };
    } else if n.alpha.is_some() {
        s.source = PpeSource::Mixed { alpha };
    }
    if let Some(c) = n.closure {
        s.closure = match c {
            ClosureKind::Tangent => EosClosure::Tangent,
            ClosureKind::Linearised => EosClosure::Linearised,
        };
    }
    s.gas_alpha = n.gas_alpha;
    s.relaxation_time = n.relaxation_time;
    if let Some(t) = n.pressure_theta {
        s.pressure_theta = t;
    }
    if let Some(g) = n.shift_gas {
        s.shifting.gas = g;
    }
    if let Some(v) = n.max_speed {
        s.max_speed = v;
    }
    if let Some(r) = n.cross_phase_radius {
        // At or past the largest support a stencil is enlarged to, nothing is left out.
        s.cross_phase_radius = (r * l0 < s.gfd.max_support).then_some(r);
    }
    // Past the largest support the fit weights are zero anyway: nothing more is left out.
    s.gas_cross_phase_radius = n.gas_cross_phase_radius;
    if let Some(d) = n.phase_density {
        s.phase_density = match d {
            PhaseDensityKind::AllPhases => PhaseDensity::AllPhases,
            PhaseDensityKind::OwnPhaseLiquids => PhaseDensity::OwnPhaseLiquids,
            PhaseDensityKind::OwnPhase => PhaseDensity::OwnPhase,
        };
    }
    if let Some(a) = n.shift_across_phases {
        s.shifting.across_phases = a;
    }
    if let Some(a) = n.shift_gas_across_phases {
        s.shifting.gas_across_phases = a;
    }
    if let Some(a) = n.shifting_coefficient {
        s.shifting.coefficient = a;
    }
    s.shifting.gas_coefficient = n.gas_shifting_coefficient;
    if let Some(g) = n.m_matrix_guard {
        s.m_matrix_guard = g;
    }
    s.gas_speed_limit = n.gas_speed_limit;
    // 0 is off (the kernel's None), so a scene's smoothing can be switched off by `--set`.
    s.gas_smoothing = n.gas_smoothing.filter(|&v| v > 0.0);
    if let Some(k) = n.droplet_below {
        s.droplet_below = k;
    }
    if let Some(k) = n.bubble_below {
        s.bubble_below = k;
    }
    if let Some(k) = n.droplet_cluster_below {
        s.droplet_cluster_below = k;
    }
    if let Some(k) = n.bubble_cluster_below {
        s.bubble_cluster_below = k;
    }
    if let Some(t) = n.bubble_after {
        s.bubble_after = t;
    }
    if let Some(w) = n.bubble_off_walls {
        s.bubble_off_walls = w;
    }
    if let Some(w) = n.bubble_divergence {
        s.bubble_divergence = w;
    }
    if let Some(w) = n.droplet_one_way {
        s.droplet_one_way = w;
    }
    if let Some(f) = n.interface_fraction {
        s.interface_fraction = f;
    }
    if let Some(c) = n.closed_gas_volume {
        s.closed_gas_volume = c;
    }
    if let Some(r) = n.retire_outside {
        s.retire_outside = r;
    }
    if let Some(f) = n.phase_divergence_renormalised {
        s.phase_divergence_renormalised = f;
    }
    if let Some(f) = n.phase_divergence {
        s.phase_divergence = f;
    }
    if let Some(f) = n.density_filter {
        s.density_filter = f;
    }
    if let Some(t) = n.orthant_tolerance {
        s.gfd.orthant_tolerance = t;
    }
    if let Some(f) = n.weight_floor {
        s.gfd.weight_floor = f;
    }
    if let Some(t) = n.gas_orthant_tolerance {
        s.gas_orthant_tolerance = Some(t);
    }
    s.gfd.parallel = scene.solver.threads > 1;
    s
}

/// Sort particles along a Morton curve of their lattice cells (L0): interleaved bits of the
/// cell indices, the sort stable so equal cells keep their order.
fn z_order<const D: usize>(particles: &mut [NewParticle<D>], l0: f64) {
    let lo: Vec<f64> = (0..D)
        .map(|a| {
            particles
                .iter()
                .map(|p| p.position[a])
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let key = |p: &NewParticle<D>| -> u64 {
        let mut k = 0u64;
        let cells: Vec<u64> = (0..D)
            .map(|a| (((p.position[a] - lo[a]) / l0).floor().max(0.0) as u64).min((1 << 21) - 1))
            .collect();
        for bit in 0..21 {
            for (a, c) in cells.iter().enumerate() {
                k |= ((c >> bit) & 1) << (bit * D as u64 + a as u64);
            }
        }
        k
    };
    particles.sort_by_cached_key(key);
}

/// The particles, domain and capacities of `scene` (validated).
pub fn setup<const D: usize>(scene: &Scene) -> Setup<D> {
    let l0 = scene.spacing;
    let mut particles = Vec::new();
    for r in &scene.fluid {
        let phase = scene.phase_index(&r.phase).unwrap_or(0);
        let rho = scene.phases[phase].density;
        let v = vector::<D>(r.velocity.as_deref().unwrap_or(&[]));
        let counts: Vec<usize> = (0..D)
            .map(|a| ((r.max[a] - r.min[a]) / l0).round() as usize)
            .collect();
        let total: usize = counts.iter().product();
        for k in 0..total {
            let mut rem = k;
            let position = Vector::<D>::from_fn(|a, _| {
                let i = rem % counts[a];
                rem /= counts[a];
                r.min[a] + (i as f64 + 0.5) * l0
            });
            let velocity = match &r.velocity_gradient {
                Some(g) => {
                    let offset = position - vector::<D>(&r.min);
                    v + Vector::<D>::from_fn(|a, _| {
                        (0..D).map(|b| g[a][b] * offset[b]).sum::<f64>()
                    })
                }
                None => v,
            };
            particles.push(NewParticle {
                position,
                velocity,
                phase: PhaseId(phase as u8),
                rest_density: rho,
            });
        }
    }
    if scene.numerics.order == Some(crate::scene::ParticleOrder::ZOrder) {
        z_order(&mut particles, l0);
    }
    // The domain: the walls' extent, padded by the walls' travel over the run and 10 L0.
    let (lo, hi) = scene.wall_bounds().unwrap_or((vec![0.0; D], vec![1.0; D]));
    let travel = scene
        .walls
        .motions
        .iter()
        .map(|m| law_reach(&m.law, scene.end_time))
        .fold(0.0, f64::max);
    let pad = 10.0 * l0 + travel;
    // Above the walls (2D: y) spray may fly over an open tank: twice the walls' height more
    // (half the height was too little: in the vented sloshing tank at L0 = 0.01 a particle
    // thrown up the left wall at 4.5 m/s left the domain 0.82 m up at 7.45 s; its apex is
    // ≈ 1.3 m).
    let above = if D == 2 { 2.0 * (hi[1] - lo[1]) } else { 0.0 };
    let domain = Aabb::new(
        Vector::<D>::from_fn(|a, _| lo[a] - pad),
        Vector::<D>::from_fn(|a, _| hi[a] + pad + if a == D - 1 { above } else { 0.0 }),
    );
    let n = particles.len();
    let capacity = Capacity {
        fluid: n,
        ghosts: if D == 1 { 32 } else { 2 * n + 64 },
        max_neighbours: scene
            .numerics
            .max_neighbours
            .unwrap_or(if D == 1 { 24 } else { 64 }),
    };
    Setup {
        settings: settings::<D>(scene),
        particles,
        domain,
        capacity,
    }
}

/// The largest displacement of a motion law over `[0, end]` (m).
fn law_reach(law: &MotionLaw, end: f64) -> f64 {
    match law {
        MotionLaw::Linear { velocity } => velocity.abs() * end,
        MotionLaw::Sinusoid { amplitude, .. } | MotionLaw::RampedSinusoid { amplitude, .. } => {
            amplitude.abs()
        }
        MotionLaw::Samples { file } => samples(file).map_or(0.0, |k| {
            k.iter().map(|k| k.displacement().abs()).fold(0.0, f64::max)
        }),
    }
}

/// The kernel-side motion of a scene law (validated: a sample file that fails here was
/// readable at validation and is reported as not moving).
pub fn motion(law: &MotionLaw) -> WallMotion {
    match *law {
        MotionLaw::Linear { velocity } => WallMotion::Linear { velocity },
        MotionLaw::Sinusoid { amplitude, omega } => WallMotion::Sinusoid { amplitude, omega },
        MotionLaw::RampedSinusoid {
            amplitude,
            omega,
            ramp,
        } => WallMotion::RampedSinusoid {
            amplitude,
            omega,
            ramp,
        },
        MotionLaw::Samples { ref file } => {
            samples(file).map_or(WallMotion::Fixed, WallMotion::Samples)
        }
    }
}

/// Read a displacement time series (CSV: t in s, x in m; an optional header) and fit its
/// spline. The knots live for the rest of the program (a motion law holds them by `'static`
/// reference, as an embedded user's static array would); a file is read once per process
/// (validation, the domain's extent and the motion law all ask for it).
pub fn samples(file: &str) -> Result<&'static [Knot], String> {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static READ: OnceLock<Mutex<HashMap<String, &'static [Knot]>>> = OnceLock::new();
    let cache = READ.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(k) = cache.lock().ok().and_then(|c| c.get(file).copied()) {
        return Ok(k);
    }
    let knots = read_samples(file)?;
    if let Ok(mut c) = cache.lock() {
        c.insert(file.to_string(), knots);
    }
    Ok(knots)
}

fn read_samples(file: &str) -> Result<&'static [Knot], String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(file)
        .map_err(|e| format!("cannot read the time series: {e}"))?;
    let (mut t, mut x) = (Vec::new(), Vec::new());
    for (k, record) in reader.records().enumerate() {
        let r = record.map_err(|e| format!("line {}: {e}", k + 1))?;
        let parse = |i: usize| r.get(i).and_then(|v| v.parse::<f64>().ok());
        match (parse(0), parse(1)) {
            (Some(a), Some(b)) => {
                t.push(a);
                x.push(b);
            }
            // A header line.
            _ if k == 0 => {}
            _ => {
                return Err(format!(
                    "line {}: expected two numbers, t (s) and x (m)",
                    k + 1
                ));
            }
        }
    }
    let mut knots = vec![Knot::EMPTY; t.len()];
    cushion_boundaries::natural_spline(&t, &x, &mut knots).map_err(|e| {
        format!(
            "{}{}",
            e.reason,
            e.particle
                .map_or(String::new(), |k| format!(" (sample {})", k + 1))
        )
    })?;
    Ok(Box::leak(knots.into_boxed_slice()))
}

/// The 2D plugins: mirror walls, with the `free-surface` effect the arc method, with the
/// `frame-acceleration` effect the tank frame.
pub type Plugins2 = (MirrorWalls, Option<ArcFreeSurface>, Option<TankFrame<2>>);

/// The 1D plugins: mirror points and, with `frame-acceleration`, the tank frame.
pub type Plugins1 = (MirrorPoints, Option<TankFrame<1>>);

/// The tank frame of a scene with the `frame-acceleration` effect.
pub fn tank_frame<const D: usize>(scene: &Scene) -> Option<TankFrame<D>> {
    let f = scene.frame.as_ref()?;
    scene
        .has(Effect::FrameAcceleration)
        .then(|| TankFrame::new(vector::<D>(&f.direction), motion(&f.law)))
}

/// The 2D boundary plugins of `scene`.
pub fn plugins_2d(scene: &Scene) -> Result<Plugins2, String> {
    let w = &scene.walls;
    let slip = match w.slip {
        SlipKind::NoSlip => Slip::NoSlip,
        SlipKind::FreeSlip => Slip::FreeSlip,
    };
    let mut walls = MirrorWalls::new(slip);
    let err = |what: String| move |e: cushion_boundaries::PluginError| format!("{what}: {e}");
    for (k, b) in w.boxes.iter().enumerate() {
        let (min, max) = (vector::<2>(&b.min), vector::<2>(&b.max));
        let corners = if b.open_top {
            vec![
                Vector::<2>::new(min[0], max[1]),
                min,
                Vector::<2>::new(max[0], min[1]),
                max,
            ]
        } else {
            vec![
                min,
                Vector::<2>::new(max[0], min[1]),
                max,
                Vector::<2>::new(min[0], max[1]),
            ]
        };
        walls
            .polyline(&corners, !b.open_top)
            .map_err(err(format!("walls.boxes[{k}]")))?;
    }
    for (k, l) in w.polylines.iter().enumerate() {
        let points: Vec<Vector<2>> = l.points.iter().map(|p| vector::<2>(p)).collect();
        walls
            .polyline(&points, l.closed)
            .map_err(err(format!("walls.polylines[{k}]")))?;
    }
    for (k, m) in w.motions.iter().enumerate() {
        let dir = vector::<2>(m.direction.as_deref().unwrap_or(&[1.0, 0.0]));
        walls
            .set_motion(m.wall, dir, motion(&m.law))
            .map_err(err(format!("walls.motions[{k}]")))?;
    }
    if let Some(g) = w.guard {
        walls = walls.with_guard(g);
    }
    let arc = scene.has(Effect::FreeSurface).then(|| {
        let mut arc = ArcFreeSurface::default();
        for r in scene.free_surface.iter().flat_map(|f| &f.regions) {
            // Validated: at most MAX_SURFACE_REGIONS.
            let _ = arc
                .regions
                .push(Aabb::new(vector::<2>(&r.min), vector::<2>(&r.max)));
        }
        arc
    });
    Ok((walls, arc, tank_frame::<2>(scene)))
}

/// The 1D boundary plugins of `scene`.
pub fn plugins_1d(scene: &Scene) -> Result<Plugins1, String> {
    let mut points = MirrorPoints::new();
    for (k, p) in scene.walls.points.iter().enumerate() {
        let side = match p.fluid {
            Side::Right => 1.0,
            Side::Left => -1.0,
        };
        let law = scene
            .walls
            .motions
            .iter()
            .find(|m| m.wall == k)
            .map_or(WallMotion::Fixed, |m| motion(&m.law));
        points
            .add(p.x, side, law)
            .map_err(|e| format!("walls.points[{k}]: {e}"))?;
    }
    Ok((points, tank_frame::<1>(scene)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gas_smoothing_zero_is_off_and_the_cluster_sizes_reach_the_kernel() {
        let scene = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            crate::builtin::parse(
                crate::builtin::get("sloshing-air").expect("built-in"),
                &sets,
            )
            .expect("parses")
        };
        let base = settings::<2>(&scene(&[]));
        assert_eq!(base.gas_smoothing, Some(0.5));
        assert_eq!(
            (base.droplet_cluster_below, base.bubble_cluster_below),
            (0, 0)
        );
        let s = scene(&[
            "numerics.gas_smoothing=0",
            "numerics.droplet_cluster_below=5",
            "numerics.bubble_cluster_below=6",
        ]);
        assert!(s.validate().is_empty(), "{:?}", s.validate());
        let set = settings::<2>(&s);
        assert_eq!(set.gas_smoothing, None);
        assert_eq!(
            (set.droplet_cluster_below, set.bubble_cluster_below),
            (5, 6)
        );
        for bad in ["-0.1", "1.5"] {
            let errors = scene(&[&format!("numerics.gas_smoothing={bad}")]).validate();
            assert!(
                errors.iter().any(|e| e.field == "numerics.gas_smoothing"),
                "{bad}: {errors:?}"
            );
        }
    }

    #[test]
    fn z_order_keeps_the_particles_and_groups_neighbours() {
        let scene = |order: &str| {
            crate::builtin::parse(
                crate::builtin::get("two-layer-box").expect("built-in"),
                &[format!("numerics.order=\"{order}\"")],
            )
            .expect("parses")
        };
        let (a, b) = (
            setup::<2>(&scene("regions")).particles,
            setup::<2>(&scene("z-order")).particles,
        );
        let key = |p: &NewParticle<2>| ((p.position[0] * 1e6) as i64, (p.position[1] * 1e6) as i64);
        let (mut ka, mut kb): (Vec<_>, Vec<_>) =
            (a.iter().map(key).collect(), b.iter().map(key).collect());
        ka.sort();
        kb.sort();
        assert_eq!(ka, kb, "the same particles");
        // The first four along the curve are the 2 × 2 cells at the lower-left corner.
        let l0 = 0.01;
        for p in &b[..4] {
            assert!(
                p.position[0] < 2.0 * l0 && p.position[1] < 2.0 * l0,
                "{:?}",
                p.position
            );
        }
    }
}
