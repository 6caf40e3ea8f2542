"""The scene schema: frozen dataclasses, one per TOML table.

Every key a config may hold is declared once, with its unit and meaning in ``doc``: the
scene's tables here, the [validation] and [render] tables in ``outputs``, the names a key
may take in ``fields``. Numerical parameters carry documented defaults; material constants never
do (a missing density is an error, not a silent 1000). Lengths are in metres and times in
seconds; any other unit is in the key's name (``key="friction_angle_deg"`` of ``doc``, the
code reading the field as ``friction_angle``).

This module imports neither taichi nor numpy: ``taichi-sph check`` must be able to
read a scene without starting Taichi.
"""
from __future__ import annotations

from dataclasses import dataclass

from . import variants
from .fields import (  # noqa: F401 (the registries, read as schema.X too)
    Kernel, Arch, Precision, Phase, WallNormal, WallGradient, WallContinuity, ProbeQuantity,
    StressDiffusionRegion, InterfaceStress, InterfaceName, AtRestRatio, DruckerPragerFit,
    SoilSkeleton,
    ProbeInterpolation, BodyShape, InflowSection, RenderBackend, ColourBy, Colormap, ColourScale, FRAME_CHECKS, KERNELS,
    PHASES, PHASE_CODE, RMSE_INTERVAL_T, Point, Vec2, doc)
from .outputs import (  # noqa: F401
    ProbeReference, FrontReference, FrontRecord, HydrostaticCheck, GeostaticCheck,
    SoilCollapseReference, DarcyCheck, InterfaceReference, ScourOutput, InterfaceOutput,
    ValidationConfig, RenderConfig)
from .variants import DENSITY_DIFFUSION, OneOf


@dataclass(frozen=True, kw_only=True)
class CaseConfig:
    name: str = doc("case name, used for the run folder and in summary.json", required=True)
    description: str = doc("one line saying what the case is and where it comes from", "")


@dataclass(frozen=True, kw_only=True)
class RunConfig:
    end_time: float = doc("simulated time to reach, s", required=True)
    output_interval: float = doc("simulated time between frames (npz + VTK), s; 0 writes none", 0.05)
    series_interval: float = doc(
        "simulated time between rows of series.csv (energy, front, max speed), s", 0.005)
    probe_interval: float = doc("simulated time between probe samples, s; 0 samples every step", 0.0)
    checkpoint_interval: float = doc(
        "simulated time between checkpoints, s: the whole state (both phases, walls and a "
        "gate, inflows, time, step, the outputs' clocks) in RUN/checkpoint.npz, written then "
        "renamed, and at the run's end; taichi-sph run --resume RUN continues from it. 0 "
        "writes one only when the run is stopped (Ctrl-C, SIGTERM, SIGHUP)", 0.0)
    arch: Arch = doc("Taichi backend: cpu, cuda, vulkan or auto (GPU if present)", "cpu")
    precision: Precision = doc("floating point precision of the fields: f32 or f64", "f32")
    max_steps: int = doc("stop after this many steps even before end_time; 0 = no limit", 0)
    max_energy_rise: float = doc(
        "stop as unstable when the energy (kinetic, potential and internal) rises above its "
        "start by more than this fraction of |E0|, read at every series row: a blow-up that "
        "trips no particle check (scenes without inflow, whose energy can only fall; with an "
        "inflow a particle faster than twice the jet plus free fall over the domain stops "
        "it). 0 turns it off", 0.05)
    cpu_threads: int = doc("CPU threads for Taichi's cpu backend; 0 = all cores, at most "
                           "the cores present", 0)
    pin_threads: bool = doc(
        "bind Taichi's CPU worker threads one to a core, when they are as many as the cores "
        "this process may use (Linux; core/affinity.py): unbound, the operating system moved "
        "them between cores at every loop of the step, 35-56% of a 2-core machine's 2D step "
        "(benchmarks/RESULTS_step.md); false leaves them to it, as does the environment's "
        "TAICHI_SPH_PIN_THREADS=0 (several runs at once on the same cores)", True)
    max_memory_GiB: float = doc(
        "refuse a run whose estimated memory (particles, walls, cells, outputs: taichi-sph "
        "check prints it) exceeds this, GiB; 0 = 80% of this machine's memory", 0.0)
    max_particles: int = doc(
        "water particle slots, allocated once (inflows add particles, outflow frees slots for "
        "them): 0 = enough for every particle the inflows inject over the run, none reused; "
        "a run that needs more stops with a clear error", 0)


@dataclass(frozen=True, kw_only=True)
class NumericsConfig:
    dx: float = doc("initial particle spacing Δx, m", required=True)
    h_over_dx: float = doc(
        "smoothing length over spacing, h = h_over_dx·Δx: 1.2 in 2D (MODEL.md), 1.3 in 3D "
        "(with 1.2 the cubic spline lets a 3D still tank's water climb its vertical edges, "
        "6% of sqrt(gH) at H/Δx = 20; 0.5% with 1.3: docs/three_d.md)", 1.2, in_3d=1.3)
    kernel: Kernel = doc("smoothing kernel, support 2h: cubic_spline or wendland_c2 (which wants "
                         "h/Δx ≳ 1.5: at 1.2 a still tank drifts at 5% of sqrt(gH))", "cubic_spline")
    cfl: float = doc("Courant number C_cour of E33", 0.25)
    force_cfl: float = doc("coefficient of the body-force limit dt ≤ C·sqrt(h/|a|max)", 0.25)
    viscous_cfl: float = doc("coefficient of the viscous limit dt ≤ C·h²/ν", 0.125)
    gravity: Point = doc("body force per unit mass, m/s², the last axis up (y in 2D, z in 3D)",
                         (0.0, -9.81),
                        key="gravity_m_s2")
    density_diffusion: OneOf[DENSITY_DIFFUSION] = doc(
        variants.describe(DENSITY_DIFFUSION, "δ-SPH density diffusion (E12–E13)"),
        "fourtakas2019")
    delta: float = doc("δ coefficient of the density diffusion term E12", 0.1)
    water_wall: OneOf[variants.WATER_WALL] = doc(
        "the water's wall: adami2012 (dummy particles: pressure extrapolated from the water "
        "around each with the hydrostatic term, the wall's own velocity in the continuity, "
        "free slip; Adami et al. 2012) or mirror_ghosts (the earlier default: ghosts taking "
        "the water's values around their mirror points, the velocity mirrored, tuned by "
        "ghost_sampling and wall_normal; it compresses the water "
        "next to a wall, the dam break's P1 plateau +28%). See benchmarks/WALL_STUDY.md",
        "adami2012")
    ghost_sampling: OneOf[variants.GHOST_SAMPLING] = doc(
        "where a ghost samples the water (E30–E31): mirror_point (the default: around its "
        "image across the wall, the fixed ghost points of Marrone et al. 2011, velocity "
        "mirrored about the wall's own normal; a free-slip wall then leaves sliding water "
        "alone and the dam break's P1 and P2 repeat within a few percent when the time step "
        "changes) or ghost_position (around the ghost itself, as E30 writes it, with the "
        "normal of wall_normal: a sliding slab loses 17% of its speed in 0.3 s and the dam "
        "break's P1 plateau scatters over 47–121% with the time step at H/Δx = 40); see "
        "benchmarks/RESULTS_water.md",
        "mirror_point")
    wall_normal: WallNormal = doc(
        "mirror ghosts only: the normal n about which a ghost mirrors the water's velocity "
        "(free slip), for ghost_position sampling: kernel_gradient (Σ_j V_j ∇W_gj around the ghost; it tilts "
        "towards the water's bulk at free surfaces and corners) or geometric (the wall's own, "
        "towards the ghost's mirror point, which mirror_point sampling always uses; it "
        "lets the dam break's impact push water into the right wall at H/Δx = 80). A study "
        "option: see benchmarks/WALL_STUDY.md", "kernel_gradient")
    wall_gradient: WallGradient = doc(
        "kernel gradient in the water–ghost pair: kernel (as everywhere) or capped (|dW/dr| "
        "held at its peak for r below where it peaks, 2h/3 for the cubic spline and h/2 for "
        "Wendland C2, after Thomas & Couchman 1992: a ghost's push does not weaken as a "
        "particle comes closer). A study option: see benchmarks/WALL_STUDY.md", "kernel")
    wall_tension: OneOf[variants.WALL_TENSION] = doc(
        "whether a wall holds water in tension: hold_off_face (the default: a particle at "
        "least 0.4 Δx off the wall's face, near its natural standoff of Δx/2, that moves away "
        "from a ghost keeps both pressures of that pair, tension included, as the atmosphere "
        "holds real water to a wall) or push_only (the ghost's pressure always taken ≥ 0, and "
        "with mirror ghosts the water's too: walls push and never pull, which lets the "
        "wall's continuity term stretch water it does not hold, and a still tank's surface "
        "by the side walls slide off them). See benchmarks/WALL_STUDY.md", "hold_off_face")
    wall_pulls_by_tension: bool = doc(
        "dummy walls: whether a water–ghost pair that is not held (wall_tension) keeps the "
        "particle's own pressure when it is negative (true, TrixiParticles.jl's rule, the "
        "default: a particle in tension is then drawn towards the wall) or takes it ≥ 0 as "
        "the mirror ghosts do (false: a wall pulls only the pairs it holds). Set false for "
        "flow round obstacles in 3D: with true, water in tension seeps through SPHERIC Test "
        "2's box at t = 0.73-0.76 s and through a pier (configs/3d/dam_break_obstacle_3d.toml, "
        "pier_scour_3d.toml); the dam break's wall points then read 9% lower at 6 mm "
        "(docs/three_d.md)", True)
    wall_density_diffusion: bool = doc(
        "let the δ-SPH term (E12–E13) act between water and ghosts too, as between the water "
        "and its mirror images of Marrone et al. 2011 (the ghost's ρ carries the Adami "
        "hydrostatic part, which the fourtakas2019 variant takes out): it smooths the water's "
        "density along walls", False)
    wall_artificial_viscosity: bool | None = doc(
        "apply the water's artificial viscosity (E3–E6) against the wall too, to the velocity "
        "normal to it only (the wall stays free-slip): it damps impacts on walls. Not given: "
        "true with the mirror ghosts, false with the dummy particles in 2D, whose dam-break "
        "wall points it moves off De Courcy et al. 2024, and true in 3D, where without it a "
        "particle in tension sliding along a side wall is drawn through it (the 3D slab of "
        "the dam break at t = 0.89 s: docs/three_d.md); the jets set it, to stop spray at "
        "the walls' corners. See benchmarks/WALL_STUDY.md", None, in_3d=True)
    wall_continuity: WallContinuity = doc(
        "continuity (E2) of water with ghosts within its kernel: standard (the sum as "
        "written) or renormalised (the velocity divergence taken as tr(G B⁻¹) with Marrone "
        "et al. 2010's B, exact for a linear field on any arrangement, where B's smallest "
        "eigenvalue is at least 0.7). Under the dam break's turning flow the sum as written "
        "compresses the column next to the wall, which the flow thins along it (P1's plateau "
        "+28%); renormalised, beside particle shifting with R = 0, the plateau reads −5…+8% "
        "at H/Δx = 20–80 and the first peak 13–26% short. Use it with particle_shifting: "
        "without, the dam break's right corner lets a particle into the floor at "
        "t = 1.1–1.4 s. A study option: see benchmarks/RESULTS_water.md", "standard")
    particle_shifting: OneOf[variants.PARTICLE_SHIFTING] = doc(
        "particle shifting: none (the paper's δ-SPH) or sun2017 (the PST of Sun et al. 2017's "
        "δ+-SPH: each step the water moves down its concentration gradient by 4 h U_max dt "
        "Σ_j [1 + 0.2 (W_ij/W(Δx))^4] ∇W_ij V_j, ghosts included, tangentially only near a "
        "free surface; velocity and density are not changed). Without it the column of water "
        "next to a wall under a turning flow drifts off the ghost lattice and reads high (the "
        "dam break's P1 plateau +28%); see benchmarks/RESULTS_water.md", "none")
    shifting_coefficient: float = doc(
        "A of the particle shift δr = -A h U_max dt Σ[...] (Sun et al. 2017's CFL·Ma·(2h)² "
        "is A = 4); with particle_shifting only", 4.0)
    shifting_anti_clustering: float = doc(
        "R of the shift's anti-clustering factor 1 + R (W_ij/W(Δx))^4 (Sun et al. 2017: 0.2; "
        "0 leaves the plain concentration gradient, with which the dam break's energy never "
        "rises: benchmarks/RESULTS_water.md); with particle_shifting only", 0.2)
    laminar_viscosity: OneOf[variants.LAMINAR_VISCOSITY] = doc(
        "laminar viscosity of E10–E11: morris1997 (Morris et al. 1997's pairwise form of "
        "∇·(2μė), fused into the one neighbour pass), newtonian_stress (τ = 2μė from an SPH "
        "velocity gradient, as E10–E11 write it: one more neighbour pass, about 35% slower), "
        "or none", "morris1997")
    soil_wall_repulsion: float = doc(
        "D of the bounded repulsion a wall's ghosts put on soil that comes closer than its "
        "natural standoff ((D/Δx) (1 - r/Δx)² x/r for r < Δx: at most D/Δx, a soft-sphere "
        "force as in Groot & Warren 1997), in units of c_s0²: the ghosts' interpolated stress "
        "cannot push soil that the return mapping has left stress-free, which then creeps "
        "through the wall; 0 turns it off. See benchmarks/STABILITY.md", 0.1)
    soil_density_diffusion: float = doc(
        "δ of a Molteni–Colagrossi density diffusion among soil particles (E12's term with "
        "the soil's c_s0, no hydrostatic part: the soil's density does not carry its "
        "stress); 0 for none, the paper's soil. Soil that the return mapping leaves "
        "stress-free has nothing else to hold its density, which the continuity can then "
        "drive towards zero, and its neighbours' sums with it; see benchmarks/STABILITY.md",
        0.1)
    stress_diffusion: OneOf[variants.STRESS_DIFFUSION] = doc(
        "stress diffusion in the soil (E24–E26, Feng et al. 2021): feng2021 (the paper's: "
        "diffuses each particle's stress towards its soil neighbours', less the geostatic "
        "difference, so a settled layer is left alone) or none", "feng2021")
    zeta: float = doc("ζ of the stress diffusion term E24 (the paper: 0.1)", 0.1)
    stress_diffusion_region: StressDiffusionRegion = doc(
        "where the stress diffusion acts: interior (the default: only on particles whose "
        "kernel is whole, no ghost within 2h and a Shepard sum of at least 0.95, so not on the "
        "rows next to a wall or a free surface) or everywhere (E24 as written). At a wall or a "
        "free surface the sum is one-sided, and it pulls the stress there towards the "
        "geostatic differences of the soil inside, which a slope or a standing face in "
        "equilibrium does not have: everywhere, the soil on the floor under the collapse's "
        "run-out gives way (its lowest particle ends 0.1 Δx above the floor, against 0.45 Δx "
        "in the interior only) and a cohesive column's face creeps (6.0 mm in 1 s, against "
        "1.5 mm); see benchmarks/RESULTS_soil.md", "interior")
    interface_stress: InterfaceStress = doc(
        "the stress a water–soil pair carries in E2's shared momentum: water_pressure (the "
        "default: the water's pressure on both sides, continued hydrostatically to the soil "
        "particle as Adami et al. 2012 continue it into a wall, the traction the water puts on "
        "the soil's face) or both (E2 as written, (σ_i + σ_j)/(ρ_i ρ_j) with each side's own "
        "stress). With both, the kernel smooths the kink in the stress gradient at the bed's "
        "face, so the water and the soil there push apart at rest (by 0.4 g at Δx = 1 cm); "
        "only a stiff seepage drag holds them, and a saturated bed under still water stays "
        "at rest for k = 5e-4 m/s (0.2% of sqrt(gH)) but not for 5e-3 (4.9%) or more. With "
        "water_pressure it stays at rest whatever k (0.17%); benchmarks/RESULTS_coupled.md",
        "water_pressure")
    initial_jitter: float = doc(
        "a perturbed start: every body particle moved at random, uniformly within ±J·Δx "
        "along each axis, before its hydrostatic or geostatic state is computed at the moved "
        "position (0: the regular lattice). For stress tests: benchmarks/STABILITY.md", 0.0)
    jitter_seed: int = doc("seed of initial_jitter's random numbers (the same seed, the "
                           "same start)", 0)

    def wall_viscosity(self) -> bool:
        """``wall_artificial_viscosity`` as given, else the wall model's own: on for the
        mirror ghosts, off for the dummy particles."""
        if self.wall_artificial_viscosity is not None:
            return self.wall_artificial_viscosity
        return self.water_wall == "mirror_ghosts"


@dataclass(frozen=True, kw_only=True)
class WaterConfig:
    density: float = doc("reference density ρ_0, kg/m³", required=True, key="density_kg_m3")
    dynamic_viscosity: float = doc("dynamic viscosity μ, Pa·s (water: 1.0e-3)", required=True,
                                   key="dynamic_viscosity_Pa_s")
    sound_speed: float = doc(
        "numerical sound speed c_f0, m/s; 0 derives it from E9 as "
        "10·max(sqrt(p_max/ρ_0), u_max) with p_max = ρ_0 g H and u_max = sqrt(2 g H), "
        "H the tallest water body", 0.0, key="sound_speed_m_s")
    max_speed: float = doc(
        "expected largest flow speed u_max for E9, m/s; 0 uses the larger of sqrt(2 g H) and "
        "the fastest initial water body's speed", 0.0, key="max_speed_m_s")
    artificial_alpha: float = doc("Monaghan artificial viscosity α_Π (E3–E6)", 0.1)
    artificial_beta: float = doc("Monaghan artificial viscosity β_Π (E3–E6)", 1.0)


@dataclass(frozen=True, kw_only=True)
class SoilConfig:
    density: float = doc("initial density ρ_s, kg/m³", required=True, key="density_kg_m3")
    youngs_modulus: float = doc("Young's modulus E, Pa", required=True,
                                key="youngs_modulus_Pa")
    poisson_ratio: float = doc("Poisson's ratio ν (G = E/(2(1+ν)), K = E/(3(1-2ν)))",
                               required=True)
    friction_angle: float = doc("internal friction angle φ, degrees (E15–E16)", required=True,
                                key="friction_angle_deg")
    cohesion: float = doc("cohesion c, Pa (E15–E16)", required=True, key="cohesion_Pa")
    drucker_prager_fit: DruckerPragerFit = doc(
        "which Mohr–Coulomb states the Drucker–Prager cone (α_φ, k_c) matches: plane_strain "
        "(E15–E16, the paper's, for plane strain), triaxial_compression (the cone through "
        "Mohr–Coulomb's compression corners, exact where two principal stresses are equal "
        "and smaller in magnitude: a column's, a footing's) or triaxial_extension (through "
        "the extension corners, the weaker cone). The plane-strain cone is a 3D sand of "
        "φ = 21° in triaxial compression at φ = 30° (docs/three_d.md)", "plane_strain",
        in_3d="triaxial_compression")
    dilatancy_angle: float = doc("dilatancy angle ψ of the plastic potential E17, degrees "
                                 "(0 in the paper's cases)", 0.0, key="dilatancy_angle_deg")
    at_rest_ratio: AtRestRatio = doc(
        "lateral stress ratio K0 of the geostatic state (initial stress and the stress "
        "diffusion's E26): jaky (E27, K0 = 1 - sin φ) or elastic (ν/(1-ν), the confined "
        "elastic column)", "jaky")
    artificial_alpha: float = doc(
        "Monaghan artificial viscosity α_Π of the soil (E3–E6, with the soil's sound speed "
        "c_s0; the paper's 0.1). It sets how far the soil collapse runs out: at Δx = 2.5 mm "
        "95% of the soil lies within 0.353 m of the wall with 0.1 and 0.319 m with 0.5, "
        "Bui's profile 0.320 m (benchmarks/RESULTS_soil.md)", 0.1)
    artificial_beta: float = doc("Monaghan artificial viscosity β_Π of the soil (E3–E6; the "
                                 "paper's 1.0)", 1.0)
    porosity: float = doc("porosity n of the seepage force E28 (0 < n < 1); needed when the "
                          "scene has water too", 0.0)
    permeability: float = doc("permeability coefficient k of the seepage force E28, m/s (the "
                              "erodible bed's sand: 5e-4, i.e. 0.05 cm/s); needed when the scene "
                              "has water too", 0.0, key="permeability_m_s")
    skeleton: SoilSkeleton = doc(
        "deformable (the paper's: the soil moves under E2 with Drucker–Prager, and water meets "
        "it at an interface) or rigid_porous (a fixed porous skeleton the water flows through: "
        "the soil never moves, water bodies may overlap soil bodies, and between the phases "
        "only the seepage force E28–E29 acts; the Darcy check, configs/checks/darcy_column.toml)",
        "deformable")


@dataclass(frozen=True, kw_only=True)
class MaterialsConfig:
    water: WaterConfig | None = doc("weakly compressible water (linear EOS, E8)", None)
    soil: SoilConfig | None = doc("elastic–perfectly plastic Drucker–Prager soil (E14–E22)",
                                  None)


@dataclass(frozen=True, kw_only=True)
class DomainConfig:
    min: Point = doc("lower-left corner of the simulated region, m; a particle leaving it stops "
                     "the run. Its length sets the scene's dimension: [x, y] a 2D scene "
                     "(plane strain for soil), [x, y, z] a 3D one, z up", required=True)
    max: Point = doc("upper-right corner of the simulated region, m", required=True)
    dimension: int = doc("2 or 3: the scene's dimension; 0 (the default) takes it from the "
                         "length of min, and a value given must agree with it", 0)
    outflow: bool = doc("water and soil that leave the domain, or an open tank (past its "
                        "walls' outer faces: over a wall's top), are removed and their slots "
                        "reused, instead of stopping the run", False)


@dataclass(frozen=True, kw_only=True)
class TankConfig:
    min: Point = doc("inner lower-left corner of the tank (the wall faces), m", required=True)
    max: Point = doc("inner upper-right corner of the tank, m (the top is open unless lid = true)",
                    required=True)
    layers: int = doc("ghost particle layers behind each wall face; 0 = enough to fill the "
                      "kernel support (ceil(2h/Δx))", 0)
    lid: bool = doc("close the top with a wall as well", False)


@dataclass(frozen=True, kw_only=True)
class WallConfig:
    name: str = doc("name of the wall block", required=True)
    min: Point = doc("lower-left corner of the solid box filled with ghost particles, m", required=True)
    max: Point = doc("upper-right corner of the solid box, m", required=True)
    shape: BodyShape = doc(
        "box (the box [min, max] is solid) or cylinder (3D only: the vertical cylinder "
        "inscribed in the box, a pier or a pile; its ghosts on rings half a spacing inside "
        "its surface; a body may pass through it, its particles inside the cylinder left out)",
        "box")
    lift_speed: float = doc("a gate: the box rises at this speed from t = 0, m/s (0: a fixed "
                            "wall; a gate removed at t = 0 is simply left out)", 0.0,
                            key="lift_speed_m_s")
    lift_height: float = doc("how far a lifted box rises before it stops, m (0: until its "
                             "bottom reaches the domain's top)", 0.0)


@dataclass(frozen=True, kw_only=True)
class InflowConfig:
    name: str = doc("name of the inflow", required=True)
    position: Point = doc("centre of the nozzle's exit, m", required=True)
    width: float = doc("width of the jet at the exit, m (a whole number of spacings); in 3D "
                       "the diameter of a round section, or a rectangle's side across x "
                       "(across y for a jet along x)", required=True)
    angle: float | None = doc("2D: the direction of the jet, degrees anticlockwise from +x "
                              "(-90: straight down); 3D: use direction", None, key="angle_deg")
    direction: Point | None = doc("3D: the direction of the jet, a vector (its length does "
                                  "not matter), e.g. [0, 0, -1] straight down", None)
    section: InflowSection = doc("3D: the exit's section, round (of diameter width) or "
                                 "rectangle (width by depth)", "round")
    depth: float = doc("3D, a rectangular section: its other side, m (0: width)", 0.0)
    speed: float = doc("speed of the water at the exit, m/s (it enters E9 as u_max)",
                       required=True, key="speed_m_s")
    layers: int = doc("lattice layers of the buffer behind the exit, moving at the jet's speed "
                      "(0: enough to fill the kernel support, ceil(2h/Δx))", 0)


@dataclass(frozen=True, kw_only=True)
class BodyConfig:
    name: str = doc("name of the body", required=True)
    phase: Phase = doc("material phase of its particles: water or soil", required=True)
    min: Point = doc("lower-left corner of the rectangular body (of a cylinder's box), m",
                     required=True)
    max: Point = doc("upper-right corner of the rectangular body (of a cylinder's box), m",
                     required=True)
    shape: BodyShape = doc(
        "box (the box [min, max]) or cylinder (3D only: the vertical cylinder inscribed in "
        "the box, its axis along z through the box's middle, its diameter the box's width in "
        "x and in y, which must be equal; its box is what must lie clear of walls and "
        "other bodies)", "box")
    velocity: Point = doc("initial velocity, m/s", (0.0, 0.0), key="velocity_m_s")
    hydrostatic: bool = doc(
        "start at rest under gravity: water with hydrostatic pressure and the density the EOS "
        "gives for it; soil with the geostatic stress σ_yy = -ρ g (depth), σ_xx = σ_zz = "
        "K0 σ_yy (materials.soil.at_rest_ratio; in 3D σ_zz vertical, σ_xx = σ_yy)", True)

    @property
    def volume_fraction(self) -> float:
        """The body's share of its box: 1 for a box, π/4 for a cylinder."""
        return 1.0 if self.shape == "box" else 0.25 * 3.141592653589793


@dataclass(frozen=True, kw_only=True)
class ProbeConfig:
    name: str = doc("probe name, the column prefix in probes.csv", required=True)
    position: Point = doc("probe point, m (on a wall face for wall pressure); for a sensor of "
                         "finite size, one end of its face", required=True)
    extent: Point = doc("a sensor's face, from position to position + extent, m: the probe reads "
                       "the mean of `samples` points spread evenly along it (cell centres); "
                       "(0, 0) is a point probe", (0.0, 0.0))
    samples: int = doc("points averaged across a sensor's face (extent ≠ 0)", 10)
    quantity: ProbeQuantity = doc(
        "what it measures: pressure, from the water particles within the kernel support "
        "(read as `interpolation` says), or wall_force, for a face on a wall: the force the "
        "ghosts behind the face exert on the water, out of the wall, per unit length of face "
        "(Pa; the momentum the wall takes from the flow, as a transducer's membrane "
        "integrates it; one reading per face, `samples` unused), or soil_vertical_stress: "
        "the soil's σ_yy at a point (Pa, compression negative; the Shepard average over the "
        "soil within 2h), which times a stress wave through a bed (validation.scour)",
        "pressure")
    interpolation: ProbeInterpolation = doc(
        "how a point reads the water around it: shepard (Σ p_j W V_j / Σ W V_j, the mean of "
        "the water within 2h; on a wall's face it reads the water about half a spacing "
        "inside) or "
        "linear (a first-order moving-least-squares fit, which reproduces a linear field and "
        "so reads the value at the face itself; where the water around the point is too "
        "sparse to fit a plane it falls back to shepard)", "shepard")

    @property
    def reads_soil(self) -> bool:
        """True for a soil-stress probe; the others read the water (or a wall's force on
        it)."""
        return self.quantity == "soil_vertical_stress"

    @property
    def column(self) -> str:
        """Its column in probes.csv: NAME_p_Pa (water pressure, a wall's force per length)
        or NAME_sigma_yy_Pa (the soil's vertical stress)."""
        return f"{self.name}_sigma_yy_Pa" if self.reads_soil else f"{self.name}_p_Pa"

    def points(self) -> list[tuple[float, float]]:
        """The points the probe samples: its position, or the centres of `samples` equal
        parts of its face."""
        if not any(self.extent):
            return [tuple(self.position)]
        axes = range(len(self.position))
        if self.quantity == "wall_force":           # the face as a whole, from its centre
            return [tuple(self.position[k] + 0.5 * self.extent[k] for k in axes)]
        return [tuple(self.position[k] + self.extent[k] * (i + 0.5) / self.samples
                      for k in axes) for i in range(self.samples)]


@dataclass(frozen=True, kw_only=True)
class SceneConfig:
    """A whole scene: the root of a TOML config."""
    case: CaseConfig = doc("what the case is", required=True)
    run: RunConfig = doc("how long and where to run", required=True)
    numerics: NumericsConfig = doc("discretisation and numerical terms", required=True)
    materials: MaterialsConfig = doc("material constants per phase", required=True)
    domain: DomainConfig = doc("the simulated region", required=True)
    tank: TankConfig | None = doc("an open rectangular tank of ghost walls", None)
    walls: tuple[WallConfig, ...] = doc("extra solid boxes of ghost particles", factory=tuple)
    bodies: tuple[BodyConfig, ...] = doc("particle bodies", factory=tuple)
    inflows: tuple[InflowConfig, ...] = doc(
        "nozzles that inject water: a buffer of lattice layers behind each exit moves at the "
        "jet's speed, and each of its particles that crosses the exit joins the water while a "
        "new one takes its place one buffer length back", factory=tuple)
    probes: tuple[ProbeConfig, ...] = doc("point probes", factory=tuple)
    validation: ValidationConfig = doc("comparison with reference data",
                                       factory=lambda: ValidationConfig())
    render: RenderConfig = doc("pictures and videos (taichi-sph render, run --video, --gui)",
                               factory=lambda: RenderConfig())

    @property
    def dim(self) -> int:
        """The scene's dimension, 2 or 3 (domain.min's length); its last axis is up."""
        return len(self.domain.min)
