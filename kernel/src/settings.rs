//! What a simulation computes: phases, effects, time-step rule, pressure source.

use crate::error::KernelError;
use crate::geometry::Vector;
use crate::gfd::GfdSettings;
use crate::particles::PhaseId;

/// Most phases a simulation holds.
pub const MAX_PHASES: usize = 4;

/// How a phase responds to pressure.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum PhaseModel {
    /// Incompressible: the PPE enforces ρ = ρ₀ (paper Eq. 5 with ρ^(k+1) = ρ₀).
    Incompressible,
    /// Compressible by the polytropic law `p/ρⁿ = const` (paper Eqs. 17–24).
    Polytropic {
        /// Polytropic index n (γ = 1.4 for adiabatic air).
        index: f64,
        /// Reference (initial) absolute pressure p₀ (Pa).
        reference_pressure: f64,
    },
}

/// Material properties of one phase.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PhaseProperties {
    /// Reference density ρ₀ (kg/m³).
    pub density: f64,
    /// Dynamic viscosity μ (Pa·s).
    pub viscosity: f64,
    /// Pressure response.
    pub model: PhaseModel,
}

impl PhaseProperties {
    /// Air at NTP: ρ = 1.204 kg/m³, μ = 1.983e-5 Pa·s, polytropic with n = 1.4 about
    /// p₀ = 101 325 Pa (paper §4.2, §5).
    pub const AIR: PhaseProperties = PhaseProperties {
        density: 1.204,
        viscosity: 1.983e-5,
        model: PhaseModel::Polytropic {
            index: 1.4,
            reference_pressure: 101_325.0,
        },
    };

    /// Water: ρ = 1000 kg/m³, μ = 1e-3 Pa·s, incompressible (paper §5).
    pub const WATER: PhaseProperties = PhaseProperties {
        density: 1000.0,
        viscosity: 1e-3,
        model: PhaseModel::Incompressible,
    };
}

/// The effects a scene calls for (a bit set). A stage whose effect is off is not run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Effects(pub u16);

impl Effects {
    /// Nothing: inviscid, weightless.
    pub const NONE: Effects = Effects(0);
    /// Gravity in the predictor.
    pub const GRAVITY: Effects = Effects(1);
    /// Viscous term in the predictor (GFD Laplacian, harmonic-mean μ, Eq. A11).
    pub const VISCOSITY: Effects = Effects(1 << 1);
    /// Free-surface detection and its Dirichlet condition `p = p_atm`.
    pub const FREE_SURFACE: Effects = Effects(1 << 2);
    /// Plugin body accelerations (tank-frame inertial force).
    pub const BODY_FORCE: Effects = Effects(1 << 3);
    /// Collision guard between fluid particles (see [`Collision`]).
    pub const COLLISION: Effects = Effects(1 << 4);
    /// Particle shifting (see [`Shifting`]).
    pub const SHIFTING: Effects = Effects(1 << 5);
    /// No tension in incompressible phases: pressures from the solve below the lowest ambient
    /// pressure are raised to it before the corrector. The ambient is the atmosphere (gauge
    /// zero) or, when a gas phase is modelled, the lowest gas pressure if that is below
    /// atmospheric: water under a gas pocket expanded below atmospheric legitimately sits below
    /// zero gauge (hydrostatics only raises the pressure below an interface), and clamping it
    /// to zero breaks the pressure continuity at the interface. Water at a free surface
    /// cavitates or separates rather than pulling on its neighbours or a wall; without this,
    /// the spurious suction the approximate projection produces at a jet or an impact clumps
    /// particles together.
    pub const NO_TENSION: Effects = Effects(1 << 6);

    /// Whether every bit of `other` is set.
    pub const fn contains(self, other: Effects) -> bool {
        self.0 & other.0 == other.0
    }
}

impl core::ops::BitOr for Effects {
    type Output = Effects;
    fn bitor(self, rhs: Effects) -> Effects {
        Effects(self.0 | rhs.0)
    }
}

/// How Δt is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TimeStep {
    /// Always `dt` (s).
    Fixed {
        /// The step (s).
        dt: f64,
    },
    /// `Δt = min(max_dt, courant · L0 / v_max)` (paper Eq. 11: courant = 0.2).
    Courant {
        /// Largest step (s).
        max_dt: f64,
        /// Courant number.
        courant: f64,
    },
}

/// Right-hand side of the water rows of the PPE (method notes §3).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum PpeSource {
    /// The paper's density-invariance source `(ρ* − ρ₀)/(Δt² ρ₀)` (Eq. 5).
    Density,
    /// `α (ρ* − ρ₀)/(Δt² ρ₀)`, α ≈ 1/F of the notes.
    RelaxedDensity {
        /// Relaxation α in (0, 1].
        alpha: f64,
    },
    /// Velocity divergence `−∇·v*/Δt` (no density feedback: volume may drift).
    Divergence,
    /// Divergence plus relaxed density: `−∇·v*/Δt + α (ρ* − ρ₀)/(Δt² ρ₀)`.
    Mixed {
        /// Weight α of the density term.
        alpha: f64,
    },
}

/// The collision guard (Koshizuka et al. 1998, the MPS "collision model"): after the corrector,
/// two fluid particles closer than `distance · L0` that still approach each other exchange the
/// approaching part of their relative velocity inelastically (equal masses, momentum kept):
/// `Δv_i = −(1 + e)/2 · min(0, v_ij·n) n`, `n = (r_j − r_i)/|r_j − r_i|`, `v_ij = v_j − v_i`.
/// It acts only where particles are about to overlap (free-surface particles meeting, whose
/// Dirichlet pressure cannot keep them apart); the step report counts the pairs.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Collision {
    /// Trigger distance in units of L0.
    pub distance: f64,
    /// Coefficient of restitution e in [0, 1].
    pub restitution: f64,
}

impl Default for Collision {
    fn default() -> Self {
        Self {
            distance: 0.5,
            restitution: 0.2,
        }
    }
}

/// Fickian particle shifting (Lind, Xu, Stansby & Rogers 2012): after the position update
/// every fluid particle moves down the gradient of its particle concentration,
/// `δr_i = −D ∇C_i` with `D = A h |v_i| Δt`, `h = re/2` and
/// `∇C_i = Σ_j L0^d [1 + R (W_ij / W(L0))⁴] ∇W_ij` (Wendland C2 kernel of support 2h; ghosts
/// included, so a particle too close to a wall is pushed back by its own image). A particle on
/// the free surface keeps only the part of its shift along the surface (the normal from the ∇C
/// of the surface particles around it), so the surface does not spread outward; a fragment is
/// not shifted. The shift is capped at `max_shift · L0` per step. Velocities are left unchanged.
/// It keeps particle spacing regular where the divergence-based PPE lets errors accumulate
/// (near walls, in a dam-break front); it does not conserve volume exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Shifting {
    /// The coefficient A (Lind et al.: 1–6).
    pub coefficient: f64,
    /// The anti-clustering factor R of the concentration gradient (Lind et al.: 0.2).
    pub clustering: f64,
    /// Largest shift per step, in units of L0.
    pub max_shift: f64,
    /// Whether compressible particles are shifted too. A gas's spacing is its density, so this
    /// smooths real density variations (by `D ∇²C` per step) along with the disorder.
    pub gas: bool,
    /// Count every phase in the concentration and shift particles next to another phase
    /// freely (only free-surface particles keep to the surface's tangent). Off (default), the
    /// concentration counts the particle's own phase and an interface particle moves only
    /// along the interface, so a gap that opens between the phases is invisible to shifting
    /// and stays; on, the particles around it are shifted into it. The price: a liquid
    /// particle shifted across the interface moves the interface, so the liquid's volume
    /// drifts (measured in the hard-cases note of issue 8).
    pub across_phases: bool,
    /// `across_phases` for the gas particles only (with `gas`): a gas particle counts every
    /// phase in its concentration and is shifted freely, away from a crowd of liquid as from one
    /// of gas; a liquid particle counts its own phase and keeps its shift along the interface,
    /// so the liquid's volume is not moved into the gas. No effect with `across_phases` set.
    pub gas_across_phases: bool,
    /// The coefficient A of the gas particles' shift (with `gas`), where it differs from the
    /// liquid's `coefficient`; `None` (default): the same. A larger A holds disordered water
    /// to its volume, but a gas's shift moves its density (see `gas`), so the two may be set
    /// apart.
    pub gas_coefficient: Option<f64>,
}

impl Default for Shifting {
    fn default() -> Self {
        Self {
            coefficient: 2.0,
            clustering: 0.2,
            max_shift: 0.1,
            gas: false,
            across_phases: false,
            gas_across_phases: false,
            gas_coefficient: None,
        }
    }
}

/// How the gas rows of the PPE close the density at the new step (method notes §3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum EosClosure {
    /// The paper's Eq. 21: `ρ^(k+1) = ρ₀ + ρ₀/(n p₀) (p^(k+1) − p₀)`, linearised about the
    /// reference state (−2.9 % in pressure at 43 % compression).
    Linearised,
    /// The tangent of `ρ = ρ₀ (p/p₀)^(1/n)` at the current pressure `p^k`:
    /// `ρ^(k+1) = ρ(p^k) + ρ(p^k)/(n p^k) (p^(k+1) − p^k)`; exact as the pressure settles.
    #[default]
    Tangent,
}

/// How the density ρ* of a gas particle is measured from its neighbours (method notes §3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum DensityEstimate {
    /// The paper's kernel sum `ρ* = m Σ w₂(r)` (Eqs. 6–8). It responds F times too strongly to
    /// a uniform compression (F = 1.63 in 1D at re = 3.1 L0, 1.49 in 2D at 2.1 L0), so a gas
    /// measured this way sounds √F too fast.
    KernelSum,
    /// The kernel sum calibrated on the regular lattice (see [`crate::density`]): exact for a
    /// uniformly compressed lattice at any compression (default).
    #[default]
    Calibrated,
}

/// Which neighbours the density sum of Eq. 6 counts. With Eq. 7's per-particle masses an
/// interface particle's sum starts at its rest density whichever is chosen; they differ as the
/// neighbourhood changes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum PhaseDensity {
    /// Every neighbour, as the paper's Eq. 6: a water particle next to compressed air reads the
    /// air's crowding as its own compression, and the density term of the PPE source then
    /// stretches the water (1D injection: the water column expands and the run blows up).
    AllPhases,
    /// Incompressible particles count their own phase only; gas particles count every phase
    /// (default: with it the 1D water column at v0 = 2 m/s and the 1D injection run, with
    /// [`PhaseDensity::AllPhases`] both blow up, and [`PhaseDensity::OwnPhase`] breaks the
    /// injection's pressure solve).
    #[default]
    OwnPhaseLiquids,
    /// Every particle counts its own phase only.
    OwnPhase,
}

/// Everything the step needs besides the buffers.
#[derive(Clone, Debug, PartialEq)]
pub struct StepSettings<const D: usize> {
    /// Initial particle spacing L0 (m).
    pub spacing: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity: Vector<D>,
    /// Effects to simulate.
    pub effects: Effects,
    /// Δt rule.
    pub time_step: TimeStep,
    /// PPE source of incompressible rows.
    pub source: PpeSource,
    /// Phase table, indexed by [`PhaseId`].
    pub phases: heapless::Vec<PhaseProperties, MAX_PHASES>,
    /// GFD fit.
    pub gfd: GfdSettings,
    /// Radius of the number-density sum of Eq. 6 (m).
    pub density_support: f64,
    /// Atmospheric pressure (Pa); pressures are stored as gauge `p − p_atm`.
    pub atmospheric_pressure: f64,
    /// Closure of the gas rows.
    pub closure: EosClosure,
    /// How gas density is measured.
    pub gas_density: DensityEstimate,
    /// Which neighbours the density sum of Eq. 6 counts.
    pub phase_density: PhaseDensity,
    /// With [`PpeSource::Mixed`], the α of the gas rows' pull toward the kernel-sum density
    /// (`None`: the source's own α).
    pub gas_alpha: Option<f64>,
    /// Relaxation time τ (s) of the density term of [`PpeSource::Mixed`] and
    /// [`PpeSource::RelaxedDensity`]: each step's α is `min(Δt/τ, 1)` instead of the source's
    /// fixed α (for the gas rows' pull as well; not with [`gas_alpha`](Self::gas_alpha)). A fixed
    /// α corrects that share of the density error per step, so the error relaxes at α/Δt per
    /// second: halving the step doubles the rate, and with it the growth of the density term's
    /// wall instability (∝ α/Δt, see [`density_filter`](Self::density_filter)); a
    /// Courant-limited step shrinks exactly when the flow is most violent. With τ the rate is
    /// 1/τ whatever the step; τ = Δt/α gives the fixed α's rows at the step Δt. `None` (the
    /// default): the fixed α.
    pub relaxation_time: Option<f64>,
    /// With [`PpeSource::Mixed`], compare the kernel sum ρ* (taken at the predicted positions
    /// r*) with the state carried to r* by the same velocity, `ρ (1 − Δt ∇·v*)`, instead of
    /// with the state at the start of the step. The plain form also counts the step's own
    /// compression, `−α ∇·v*/Δt`, a second time; for water the predicted form is the blend
    /// `−(1 − α) ∇·v*/Δt + α (ρ* − ρ₀)/(Δt² ρ₀)`.
    pub predicted_pull: bool,
    /// Time weight θ of the pressure: the momentum equation uses `(1 − θ) ∇p^k + θ ∇p^(k+1)`
    /// (the old part in the predictor) and the gas rows' continuity
    /// `(1 − θ) ∇·v^k + θ ∇·v^(k+1)`. 1 (default) is the paper's scheme, implicit like backward
    /// Euler, which damps an oscillating gas by about (ω Δt)²/2 per step; ½ is Crank–Nicolson.
    pub pressure_theta: f64,
    /// Cross-phase neighbour selection (method notes §2): neighbours of another phase are kept
    /// only within this radius, in units of L0 (the first layer; 1.5 by default); `None` keeps
    /// every neighbour within re. The density-averaged operators of Eqs. 12–13 are consistent
    /// only for a cross-phase pair that straddles the interface midway.
    pub cross_phase_radius: Option<f64>,
    /// The cross-phase radius of the gas rows, where it differs from `cross_phase_radius`
    /// (which then applies to liquid rows only), in units of L0; at or past the largest support
    /// (`GfdSettings::max_support`) it keeps every neighbour. `None` (default): the same for
    /// every row.
    pub gas_cross_phase_radius: Option<f64>,
    /// The velocity divergence of the PPE source sums over neighbours of the particle's own
    /// phase only. Off by default: the gradient coefficients were fitted with every neighbour,
    /// so dropping some breaks their consistency (Σ G_j h_j = 1); measured on the 1D water
    /// column it removes a first-step pressure jump at the interface but does not make the run
    /// stable, and at v0 = 0.2 m/s the period error is 0.96 % with it and 0.56 % without.
    /// The gas rows then no longer read the liquid's velocity: without
    /// [`Self::gas_smoothing`] tying the gas particles to their neighbours, water under air at
    /// rest (`two-layer-box`) blows up within 0.6 s; with it, it rests.
    pub phase_divergence: bool,
    /// With [`Self::phase_divergence`]: the own-phase sum renormalised so it is exact for a
    /// linear velocity field, `∇·v = tr(M⁻¹ T)` with `M = Σ_own G_j h_jᵀ` and
    /// `T = Σ_own G_j (v_j − v_i)ᵀ` (the whole stencil has `M = I`, so a particle with no
    /// neighbour of another phase is unchanged). The plain own-phase sum reads only the
    /// own-phase share of the velocity gradient at the interface (a water particle with air
    /// above sees about half its vertical gradient); this reads the particle's own phase's
    /// one-sided gradient. Where `M⁻¹` has an entry above 4 (a direction with less than a
    /// quarter of the full weight, a fragment's few neighbours) the plain sum is kept.
    /// Default false.
    pub phase_divergence_renormalised: bool,
    /// The GFD orthant tolerance of gas rows (L0), where it differs from
    /// [`GfdSettings::orthant_tolerance`](crate::gfd::GfdSettings::orthant_tolerance) (which
    /// then applies to liquid rows only); `None`: the same for every row. Default 1e-9: the
    /// liquids' 0.5 (against the flat free-surface rows) sends interface gas rows, whose liquid
    /// neighbours count only within `cross_phase_radius`, to first order, and the 2D water
    /// injection blows up at 2.33 s.
    pub gas_orthant_tolerance: Option<f64>,
    /// Scale the wall images' pressure offsets of gas particles (`ρ_o g_eff·(r_m − r_o)`,
    /// given by the plugins with the rest density) by `ρ(p_o)/ρ₀`, the gas's current density
    /// by the equation of state, so the Neumann condition `∂p/∂n = ρ g_eff·n` holds for a
    /// compressed gas (default). With the rest density, a gas compressed by a factor c sits
    /// against a wall whose images are `(c − 1) ρ₀ g·(r_m − r_o)` too low: in the 2D injection
    /// the air rows under the top wall are pushed away from it with a force that grows with
    /// the compression, their velocities grow row against row (±0.013 m/s at 1 s, the flow
    /// there is 0.001 m/s) while shifting holds their positions, and the GFD divergence of
    /// that velocity reads 50 % too much compression, which the gas rows' continuity carries
    /// into the pressure (+0.25 % off the equation of state at 1 s, +1.4 % at 2 s).
    pub gas_ghost_density: bool,
    /// Density ρ̄_ij of a cross-phase pair in Eqs. 12–13 weighted by the particles' spacings,
    /// `ρ̄ = (s_i ρ_i + s_j ρ_j)/(s_i + s_j)` with `s = (ρ₀/ρ)^(1/d)` (the particle's own
    /// volume): the ghost-fluid interface coefficient with the interface where the particles'
    /// volumes meet. The plain mean `(ρ_i + ρ_j)/2` puts the interface midway, which a
    /// compressed gas next to a liquid does not: the hydrostatic jump `ρ_w g s_w/2 + ρ_a g s_a/2`
    /// then reads as a force `g (s_w − s_a)/(s_w + s_a)` on the gas particle (0.05 g at 10 %
    /// compression, 0.18 g at 43 %). At rest (`ρ = ρ₀` for both) it is the mean. Default on;
    /// off: the paper's mean. In the 2D injection it is what keeps the interface regular past
    /// ≈ 2.3 s at Δt = 5e-4 s and in a 0.1 m wide tube.
    pub spacing_weighted_interface: bool,
    /// ρ̄_ij of a cross-phase pair as the mean density along the segment i–j,
    /// `θ ρ_i + (1 − θ) ρ_j`, with θ the share of the segment on i's side of the interface,
    /// `h_i/(h_i + h_j)`, h a particle's distance to the interface (its nearest particle of
    /// another phase less half a spacing). For neighbours on either side of the interface
    /// (h = L0/2 each) it is the paper's mean; for a pair two spacings apart it counts the
    /// phase the segment mostly runs through. Overrides `spacing_weighted_interface`.
    pub interface_fraction: bool,
    /// In a gas particle's density sum (Eq. 6), a liquid neighbour counts as the number of gas
    /// particles that would fill its volume, the gas's compression ratio `ρ/ρ₀` (at its
    /// equation-of-state density; both phases start at the spacing L0). A liquid neighbour
    /// keeps its rest spacing while the gas is compressed, so counted as one particle it reads
    /// the gas next to the interface as less dense than it is.
    pub gas_volume_weighting: bool,
    /// Surface taper of incompressible rows (after King & Lind's ISPH): a particle whose
    /// density ratio ρ*/ρ₀ lies in `[lo, hi]` has its row's off-diagonal entries and source
    /// scaled by `τ = (1 − cos(π (ρ*/ρ₀ − lo)/(hi − lo)))/2`, so the pressure blends smoothly to
    /// atmospheric in the layer below the free surface (τ = 0 below `lo`, 1 above `hi`).
    /// `None`: off.
    pub surface_taper: Option<(f64, f64)>,
    /// Filter the density error of the incompressible rows' density term
    /// ([`PpeSource::Density`], [`PpeSource::RelaxedDensity`], [`PpeSource::Mixed`]): the
    /// relative error `ρ*/ρ₀ − 1` of each non-surface particle is replaced by its
    /// Wendland-weighted mean over itself and its non-surface neighbours of its phase (images
    /// with their owner's error; `h` = half the density support). Off by default.
    ///
    /// Why: the density term feeds particle positions back into the pressure through the kernel
    /// sum ρ* (its response J), but the pressure acts through the GFD gradient G and Laplacian
    /// L, and `G L⁻¹ J` is not a restoring operator for the shortest waves (a particle
    /// checkerboard): at a wall, a particle's own mirror image makes its kernel sum see a
    /// checkerboard that the GFD divergence and gradient do not, and with no-slip images the
    /// checkerboard's velocity is invisible to the divergence source too, so nothing damps it.
    /// Measured on the still open tank (`hydrostatic`, L0 = 0.02 m, Δt = 1 ms, mixed α = 0.01):
    /// without the filter a checkerboard at the bottom corners grows as e^(1.74 t) (largest
    /// speed 1e-6 m/s at 2.5 s, 1e-4 at 5.2 s; the run fails at 8.27 s); the rate scales with
    /// α/Δt (α = 0.04: 5.4 /s; Δt = 0.5 ms: 3.6 /s), is 1.79 /s by the step's Jacobian on a
    /// 0.3 × 0.2 m tank, and vanishes with the pure divergence source or free-slip walls. With
    /// the filter the short-wave part of the error is removed and the long-wave volume
    /// control kept: the rate drops to ≈ 0.22 /s (largest speed 6e-7 m/s at 10 s, 6.4e-6 m/s at
    /// 20 s), a residual growth not yet removed.
    pub density_filter: bool,
    /// A particle faster than this (m/s) stops the step with an error: a blow-up guard.
    pub max_speed: f64,
    /// Retire fluid particles that leave the neighbour-search domain instead of stopping the
    /// run (off by default). At the end of a step a particle less than one L0 inside the
    /// domain's edge (where the next predictor could carry it out) is removed, counted in
    /// [`StepReport::retired`](crate::step::StepReport::retired) by phase, and the stencils
    /// are rebuilt at the new positions. For open tanks whose spray is thrown over a wall: the
    /// mass it carries is lost, which the report shows. Off, a particle leaving the domain is
    /// an error ([`KernelError::OutsideDomain`]), as it must be in a closed tank, where it
    /// means a particle escaped a wall.
    pub retire_outside: bool,
    /// Speed limit of gas particles (m/s; `None`, the default, for none). After the
    /// projection and the collision guard, a gas particle faster than this is slowed to it
    /// (its direction kept), and the step report counts it
    /// ([`StepReport::speed_limited`](crate::step::StepReport::speed_limited)). A stabilisation
    /// for violent two-phase flows: the air's inertia is a thousandth of the water's, and a
    /// gas particle squeezed between water and a wall, or next to a pressure spike, can be
    /// thrown at hundreds of m/s in a step and carry the run's blow-up. What it changes: the
    /// kinetic energy (and momentum) of the limited gas particles only; the count shows
    /// whether it acts on a few particles now and then or on the flow.
    pub gas_speed_limit: Option<f64>,
    /// Gas velocity smoothing ε (`None`, the default, for none): after the projection every gas
    /// particle's velocity moves toward the kernel-weighted mean of its neighbours' (XSPH,
    /// Monaghan 1989), `v_i += ε Σ_j W_ij (v_j − v_i) / Σ_j W_ij` over every neighbour of every
    /// phase, wall images by their velocity rule (Wendland C2 kernel of support `re`), with
    /// ε in (0, 1]. A stabilisation for a gas next to a liquid: the air's inertia is a
    /// thousandth of the water's, so a pressure difference of a few pascals between
    /// neighbouring air particles throws one about, and an air particle moving against the
    /// water around it is what carries the sloshing tank's blow-ups at the water–air contact
    /// line. What it changes: the velocities (and so the paths) of gas particles only, as an
    /// added gas viscosity of order `ε re² / Δt` would, which keeps them moving with their
    /// surroundings; the liquid's momentum and energy are untouched (the gas's kinetic-energy
    /// change falls into the energy budget's "rest").
    pub gas_smoothing: Option<f64>,
    /// Parameters of the collision guard (used when [`Effects::COLLISION`] is on).
    pub collision: Collision,
    /// Parameters of particle shifting (used when [`Effects::SHIFTING`] is on).
    pub shifting: Shifting,
    /// A particle with fewer neighbours than this (ghosts included), or with a degenerate
    /// stencil, is a fragment (a drop of spray): it gets `p = p_atm` and no pressure gradient,
    /// and moves by gravity alone. 0 turns this off.
    pub ballistic_below: usize,
    /// A liquid particle with fewer neighbours of its own phase than this (its own mirror
    /// images not counted) is a droplet inside another phase: its pressure row keeps the
    /// Laplacian but drops the source, so its pressure is the one the phase around it gives
    /// (a single particle's divergence against the air around it, or against its own images
    /// in a corner, is not a compression of the liquid, and solved as one it gave a lone drop
    /// 270 kPa). 0 (the default) turns this off; it only matters with a second phase.
    pub droplet_below: usize,
    /// One-way droplets: a droplet (see [`StepSettings::droplet_below`]) is carried by the gas
    /// around it but does not displace it. A gas particle's stencils, density sum and shifting
    /// leave droplets (and their images) out, a droplet is not shifted, and in the collision
    /// guard a gas particle bounces off a droplet (the gas takes the whole change, the mass
    /// ratio's limit). A droplet that a particle of another phase is closer to than the
    /// collision distance stays a droplet until it has gone (rejoining the liquid would put the
    /// pair into each other's stencils at a fraction of L0).
    /// A drop one spacing across cannot be resolved by the gas's stencils: a gas that must flow
    /// round it reads its own divergence as compression, in a closed box everywhere (the
    /// drop-in-air reproducer). What it changes: the gas no longer feels the droplets' volume
    /// (at most the droplets' share of a region, which the step report counts); the droplets
    /// still feel the gas's pressure and viscosity. Off by default.
    pub droplet_one_way: bool,
    /// A gas particle with fewer neighbours of its own phase than this (its own mirror images
    /// not counted) is a bubble: air drawn into the liquid, one spacing across. It moves with
    /// the liquid around it: its pressure row keeps the Laplacian but drops the source and the
    /// equation of state's term, so its pressure is the one the liquid around it gives, and
    /// after the projection its velocity is the Wendland-weighted mean of its liquid neighbours'
    /// (images included); it is not shifted, and neither the no-tension floor nor a cavity's
    /// pressure reads it. A single gas particle's divergence against the water around it is
    /// not a compression of the gas, and solved as one (its inertia a thousandth of the
    /// water's) it was what both hard cases ended at: in the sealed sloshing tank an air
    /// particle drawn 2 cm under the surface went to −120 kPa gauge in one step, below
    /// vacuum, and the no-tension floor let the water round it follow. What it changes: a bubble
    /// neither rises through the liquid (no buoyant slip) nor keeps its own volume; its mass
    /// stays (the particle is kept, and rejoins the gas once it has this many gas neighbours
    /// again). 0 (the default) turns this off; it only matters with a gas phase.
    pub bubble_below: usize,
    /// A liquid particle in a cluster of fewer particles than this is a droplet, as by
    /// [`StepSettings::droplet_below`]: the cluster is the connected set of liquid particles of
    /// its phase linked through neighbours within the support (mirror images not counted).
    /// `droplet_below` judges a particle by its own neighbour count, so a ligament of two to
    /// four particles in the air (each with a neighbour or three of its own phase) keeps its
    /// source rows: its divergence against the gas flowing round it is solved as a compression
    /// of the liquid (a 2 × 2 drop in air read 714–719 Pa against the air's 740–743 Pa). What
    /// it changes: every particle of such a cluster gets the droplet's row (the Laplacian, no
    /// source), and with [`StepSettings::droplet_one_way`] the droplet's one-way coupling. In
    /// the sealed sloshing tank, whose runs end at such ligaments, it did not carry the runs
    /// further (issue 8, session 22). 0 (the default) turns this off; the search costs one pass
    /// over the neighbour lists a step.
    pub droplet_cluster_below: usize,
    /// A gas particle in a cluster of fewer particles than this is a bubble, as by
    /// [`StepSettings::bubble_below`]: the cluster is the connected set of gas particles of its
    /// phase linked through neighbours within the support (mirror images not counted). A
    /// pocket of a handful of air particles in the water, each with a few gas neighbours, is
    /// not caught by `bubble_below` below that handful. 0 (the default) turns this off.
    pub bubble_cluster_below: usize,
    /// A gas particle becomes a bubble (by [`StepSettings::bubble_below`] or
    /// [`StepSettings::bubble_cluster_below`]) only once the rule has held for it this long
    /// (s) without a break: air entrained into the liquid, which stays dispersed, against air
    /// caught for a moment (the cushion squeezed out ahead of a wave front, cut off from the
    /// rest of the gas for a few steps), which keeps its equation of state. The time since
    /// the rule began to hold is kept per particle (and carried by checkpoints); a break in
    /// it starts the wait again, and so does editing the particles
    /// ([`crate::step::Simulation::particles_mut`]). 0 (the default): at once.
    pub bubble_after: f64,
    /// A gas particle within one spacing of a wall (its own mirror image closer than 2 L0)
    /// is never a bubble: air on a wall (the film a front runs over, the air caught in a
    /// corner) is held by the wall, not dispersed in the liquid, and keeps its equation of
    /// state. It reads the walls' mirror images, so needs mirror walls and a support of at
    /// least 2 L0. Only with [`StepSettings::bubble_below`] or
    /// [`StepSettings::bubble_cluster_below`]; off by default.
    pub bubble_off_walls: bool,
    /// A bubble's pressure row keeps the liquid's divergence source `−∇·v*/Δt` (over every
    /// neighbour its stencil keeps, whatever [`StepSettings::phase_divergence`] says) with its
    /// Laplacian, instead of the Laplacian alone: the liquid around a
    /// bubble is held to the volume it has, as around a liquid particle, where with the
    /// Laplacian alone nothing constrains the divergence at the bubble and the liquid may
    /// open round it. Off by default; only with a bubble rule.
    pub bubble_divergence: bool,
    /// The gas fills what the liquid leaves of a closed, rigid container, so its total volume
    /// is fixed: after each solve every pressure (gas and liquid) is shifted by one constant so
    /// that the gas particles' volumes by the equation of state, `Σ ρ₀/ρ(p)` over the gas,
    /// keep their initial sum. A uniform shift changes no pressure difference, so no force of
    /// that step; it removes the drift of the gas's pressure level, which the GFD divergence
    /// (not conservative: its volume-weighted sum over a closed box is not zero) integrates
    /// into every gas particle's state (in the 2P dam break the air reads itself compressed by
    /// 1.0 % at 0.2 s and 4.5 % at 1.8 s while its Voronoi area shrank by 0.2 % and 1.6 %).
    /// Not for a gas open to an atmosphere (a free surface), behind a moving wall, or losing
    /// particles. The step report gives the shift. Off by default.
    pub closed_gas_volume: bool,
    /// M-matrix guard of the PPE: a row whose GFD Laplacian has a negative weight (which lets
    /// the pressure oscillate from particle to particle) is replaced by the MPS Laplacian
    /// `2d/(λ n₀) Σ w(r_ij)(p_j − p_i)`, whose weights are all positive. The step report counts
    /// the rows replaced.
    pub m_matrix_guard: bool,
}

impl<const D: usize> StepSettings<D> {
    /// Water under gravity `g` at spacing `l0`, with viscosity and a free surface, Courant
    /// Δt up to `max_dt`, and the mixed PPE source.
    pub fn water(l0: f64, g: Vector<D>, max_dt: f64) -> Self {
        let gfd = GfdSettings::standard::<D>(l0);
        let mut phases = heapless::Vec::new();
        let _ = phases.push(PhaseProperties::WATER);
        Self {
            spacing: l0,
            gravity: g,
            effects: Effects::GRAVITY | Effects::VISCOSITY | Effects::FREE_SURFACE,
            time_step: TimeStep::Courant {
                max_dt,
                courant: 0.2,
            },
            source: PpeSource::Mixed { alpha: 0.01 },
            phases,
            gfd,
            density_support: gfd.support,
            atmospheric_pressure: 101_325.0,
            closure: EosClosure::Tangent,
            gas_density: DensityEstimate::Calibrated,
            phase_density: PhaseDensity::OwnPhaseLiquids,
            gas_alpha: None,
            relaxation_time: None,
            predicted_pull: false,
            pressure_theta: 1.0,
            cross_phase_radius: Some(1.5),
            gas_cross_phase_radius: None,
            phase_divergence: false,
            phase_divergence_renormalised: false,
            gas_orthant_tolerance: Some(1e-9),
            gas_ghost_density: true,
            spacing_weighted_interface: true,
            interface_fraction: false,
            gas_volume_weighting: true,
            surface_taper: None,
            density_filter: false,
            max_speed: 100.0,
            retire_outside: false,
            gas_speed_limit: None,
            gas_smoothing: None,
            collision: Collision::default(),
            shifting: Shifting::default(),
            ballistic_below: 4,
            droplet_below: 0,
            droplet_one_way: false,
            bubble_below: 0,
            droplet_cluster_below: 0,
            bubble_cluster_below: 0,
            bubble_after: 0.0,
            bubble_off_walls: false,
            bubble_divergence: false,
            closed_gas_volume: false,
            m_matrix_guard: false,
        }
    }

    /// Whether any rule makes droplets ([`Self::droplet_below`] or
    /// [`Self::droplet_cluster_below`]).
    pub fn marks_droplets(&self) -> bool {
        self.droplet_below > 0 || self.droplet_cluster_below > 0
    }

    /// Whether any rule makes bubbles ([`Self::bubble_below`] or
    /// [`Self::bubble_cluster_below`]).
    pub fn marks_bubbles(&self) -> bool {
        self.bubble_below > 0 || self.bubble_cluster_below > 0
    }

    /// The properties of `phase`.
    pub fn phase(&self, phase: PhaseId) -> Option<&PhaseProperties> {
        self.phases.get(phase.0 as usize)
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), KernelError> {
        let bad = |field, value, expected| {
            Err(KernelError::InvalidSetting {
                field,
                value,
                expected,
            })
        };
        if !(self.spacing.is_finite() && self.spacing > 0.0) {
            return bad("spacing", self.spacing, "a finite length > 0");
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return bad("gravity", f64::NAN, "finite components");
        }
        match self.time_step {
            TimeStep::Fixed { dt } if !(dt.is_finite() && dt > 0.0) => {
                return bad("time_step.dt", dt, "a finite time > 0");
            }
            TimeStep::Courant { max_dt, courant } => {
                if !(max_dt.is_finite() && max_dt > 0.0) {
                    return bad("time_step.max_dt", max_dt, "a finite time > 0");
                }
                if !(courant > 0.0 && courant <= 1.0) {
                    return bad("time_step.courant", courant, "a value in (0, 1]");
                }
            }
            _ => {}
        }
        match self.source {
            PpeSource::RelaxedDensity { alpha } | PpeSource::Mixed { alpha }
                if !(alpha > 0.0 && alpha <= 2.0) =>
            {
                return bad("source.alpha", alpha, "a value in (0, 2]");
            }
            _ => {}
        }
        if self.phase_divergence_renormalised && !self.phase_divergence {
            return bad(
                "phase_divergence_renormalised",
                1.0,
                "off unless phase_divergence is on (it renormalises the own-phase sum)",
            );
        }
        if let Some(tau) = self.relaxation_time {
            if !(tau.is_finite() && tau > 0.0) {
                return bad("relaxation_time", tau, "a finite time > 0");
            }
            if !matches!(
                self.source,
                PpeSource::Mixed { .. } | PpeSource::RelaxedDensity { .. }
            ) {
                return bad(
                    "relaxation_time",
                    tau,
                    "unset: only the mixed and relaxed-density sources have a density term",
                );
            }
            if let Some(a) = self.gas_alpha {
                return bad(
                    "gas_alpha",
                    a,
                    "unset with relaxation_time (it sets the gas's α)",
                );
            }
        }
        if self.phases.is_empty() {
            return bad("phases", 0.0, "at least one phase");
        }
        if let Some(t) = self.gas_orthant_tolerance
            && !(0.0..1.0).contains(&t)
        {
            return bad("gas_orthant_tolerance", t, "an offset in [0, 1) L0");
        }
        for p in &self.phases {
            if !(p.density.is_finite() && p.density > 0.0) {
                return bad("phases.density", p.density, "a finite density > 0");
            }
            if !(p.viscosity.is_finite() && p.viscosity >= 0.0) {
                return bad("phases.viscosity", p.viscosity, "a finite viscosity >= 0");
            }
            if let PhaseModel::Polytropic {
                index,
                reference_pressure,
            } = p.model
            {
                if !(index.is_finite() && index > 0.0) {
                    return bad("phases.polytropic_index", index, "n > 0");
                }
                if !(reference_pressure.is_finite() && reference_pressure > 0.0) {
                    return bad(
                        "phases.reference_pressure",
                        reference_pressure,
                        "an absolute pressure > 0",
                    );
                }
            }
        }
        self.gfd.validate()?;
        if !(self.density_support.is_finite()
            && self.density_support > 0.0
            && self.density_support <= self.gfd.support)
        {
            return bad(
                "density_support",
                self.density_support,
                "a length in (0, gfd.support]",
            );
        }
        if !(self.bubble_after.is_finite() && self.bubble_after >= 0.0) {
            return bad("bubble_after", self.bubble_after, "a finite time >= 0");
        }
        if let Some(eps) = self.gas_smoothing
            && !(eps > 0.0 && eps <= 1.0)
        {
            return bad("gas_smoothing", eps, "a value in (0, 1]");
        }
        if !(self.collision.distance > 0.0 && self.collision.distance < 1.0) {
            return bad(
                "collision.distance",
                self.collision.distance,
                "a value in (0, 1) L0",
            );
        }
        if !(0.0..=1.0).contains(&self.collision.restitution) {
            return bad(
                "collision.restitution",
                self.collision.restitution,
                "a value in [0, 1]",
            );
        }
        if !(self.shifting.coefficient >= 0.0 && self.shifting.coefficient <= 10.0) {
            return bad(
                "shifting.coefficient",
                self.shifting.coefficient,
                "a value in [0, 10]",
            );
        }
        if let Some(a) = self.shifting.gas_coefficient
            && !(0.0..=10.0).contains(&a)
        {
            return bad("shifting.gas_coefficient", a, "a value in [0, 10]");
        }
        if !(self.shifting.clustering >= 0.0 && self.shifting.clustering <= 1.0) {
            return bad(
                "shifting.clustering",
                self.shifting.clustering,
                "a value in [0, 1]",
            );
        }
        if !(self.shifting.max_shift > 0.0 && self.shifting.max_shift <= 0.5) {
            return bad(
                "shifting.max_shift",
                self.shifting.max_shift,
                "a value in (0, 0.5] (units of L0)",
            );
        }
        for (name, radius) in [
            ("cross_phase_radius", self.cross_phase_radius),
            ("gas_cross_phase_radius", self.gas_cross_phase_radius),
        ] {
            if let Some(r) = radius
                && (r.is_nan() || r <= 0.0)
            {
                return bad(name, r, "a positive radius (units of L0)");
            }
        }
        if !(self.pressure_theta >= 0.5 && self.pressure_theta <= 1.0) {
            return bad("pressure_theta", self.pressure_theta, "a value in [0.5, 1]");
        }
        if self.pressure_theta < 1.0
            && matches!(
                self.source,
                PpeSource::Density | PpeSource::RelaxedDensity { .. }
            )
        {
            return bad(
                "pressure_theta",
                self.pressure_theta,
                "1 with a density source (θ < 1 needs the divergence or mixed source)",
            );
        }
        if !(self.max_speed.is_finite() && self.max_speed > 0.0) {
            return bad("max_speed", self.max_speed, "a finite speed > 0");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The field a settings check names, or `None` when it passes.
    fn rejected(s: &StepSettings<2>) -> Option<&'static str> {
        match s.validate() {
            Ok(()) => None,
            Err(KernelError::InvalidSetting { field, .. }) => Some(field),
            Err(e) => panic!("{e:?}"),
        }
    }

    #[test]
    fn a_relaxation_time_needs_a_density_term_and_no_gas_alpha() {
        let mut s = StepSettings::<2>::water(0.01, Vector::<2>::new(0.0, -9.81), 1e-3);
        s.relaxation_time = Some(0.05);
        assert_eq!(rejected(&s), None);
        for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            s.relaxation_time = Some(tau);
            assert_eq!(rejected(&s), Some("relaxation_time"), "τ = {tau}");
        }
        s.relaxation_time = Some(0.05);
        s.source = PpeSource::Divergence;
        assert_eq!(rejected(&s), Some("relaxation_time"));
        s.source = PpeSource::Mixed { alpha: 0.01 };
        s.gas_alpha = Some(0.01);
        assert_eq!(rejected(&s), Some("gas_alpha"));
    }

    #[test]
    fn the_renormalised_divergence_needs_the_own_phase_divergence() {
        let mut s = StepSettings::<2>::water(0.01, Vector::<2>::new(0.0, -9.81), 1e-3);
        s.phase_divergence_renormalised = true;
        assert_eq!(rejected(&s), Some("phase_divergence_renormalised"));
        s.phase_divergence = true;
        assert_eq!(rejected(&s), None);
    }
}
