//! Parameters of a job: material, interaction laws, protocol and numerics (MODEL.md §1–3).
//!
//! These are the user-facing values, in the SI-derived units named in each
//! field (GPa, nm, ns, J). They are validated once, where they enter the
//! program, into a [`ValidParams`](super::valid::ValidParams) (which runs
//! [`JobParams::validate`]), and then turned into reduced coefficients by the
//! engine. Every default is
//! MODEL.md's; the ones marked "reconstruction" are ours and documented there.

use serde::{Deserialize, Serialize};

/// A parameter that failed validation: where it is, what was expected, what was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{path}: must be {expected}, got {found}")]
pub struct ParamError {
    /// Dotted path of the field, e.g. `model.material.poisson_ratio`.
    pub path: String,
    /// What a valid value looks like.
    pub expected: String,
    /// The value found, as text.
    pub found: String,
}

fn check(path: &str, ok: bool, expected: &str, found: f64) -> Result<(), ParamError> {
    if ok && found.is_finite() {
        Ok(())
    } else {
        Err(ParamError {
            path: path.to_string(),
            expected: expected.to_string(),
            // 1e300 in full is three hundred digits: large values in e-notation.
            found: if found.abs() >= 1e15 {
                format!("{found:e}")
            } else {
                format!("{found}")
            },
        })
    }
}

fn join(prefix: &str, field: &str) -> String {
    if prefix.is_empty() {
        field.to_string()
    } else {
        format!("{prefix}.{field}")
    }
}

/// Material constants of the particles (MODEL.md §1). Defaults: alumina, d = 10 nm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Young modulus E, GPa.
    pub young_modulus_gpa: f64,
    /// Poisson ratio ν, in (−1, 0.5).
    pub poisson_ratio: f64,
    /// Density of the particle material ρ_m, kg/m³.
    pub density_kg_m3: f64,
    /// Particle diameter d, nm.
    pub diameter_nm: f64,
    /// Shear viscosity η of the material, Pa·s (viscous contact stresses, §2.2).
    pub shear_viscosity_pa_s: f64,
    /// Coulomb friction coefficient μ (§2.3).
    pub friction_coefficient: f64,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            young_modulus_gpa: 382.0,
            poisson_ratio: 0.25,
            density_kg_m3: 3990.0,
            diameter_nm: 10.0,
            shear_viscosity_pa_s: 0.001,
            friction_coefficient: 0.5,
        }
    }
}

/// Elastic repulsion, modified Hertz law (§2.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElasticLaw {
    pub enabled: bool,
    /// Large-strain correction c_H of f_e = K_H d² ĥ^{3/2} (1 + c_H ĥ); 0 is plain
    /// Hertz. Default 1.5 (reconstruction).
    pub c_h: f64,
}

impl Default for ElasticLaw {
    fn default() -> Self {
        ElasticLaw {
            enabled: true,
            c_h: 1.5,
        }
    }
}

/// A law that has no parameter of its own besides the material's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Switch {
    pub enabled: bool,
}

impl Default for Switch {
    fn default() -> Self {
        Switch { enabled: true }
    }
}

/// Dispersive attraction, Hamaker's sphere–sphere formula (§2.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HamakerLaw {
    pub enabled: bool,
    /// Hamaker constant A_H, J. Default 15.2e−20 (alumina in vacuum; reconstruction).
    pub constant_j: f64,
    /// Smallest gap used in the formula, δ₀, nm. Default 0.4 (reconstruction).
    pub min_gap_nm: f64,
    /// Cutoff gap s_c in units of d; the force is shifted to zero there. Default 0.5.
    pub cutoff_gap_d: f64,
}

impl Default for HamakerLaw {
    fn default() -> Self {
        HamakerLaw {
            enabled: true,
            constant_j: 15.2e-20,
            min_gap_nm: 0.4,
            cutoff_gap_d: 0.5,
        }
    }
}

/// Strong interparticle bonds, "system II" (§2.5, reconstruction).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BondLaw {
    pub enabled: bool,
    /// Neck radius a_b in units of d. Default 0.05.
    pub neck_radius_d: f64,
    /// Bond strength σ_b, GPa. Default 5.
    pub strength_gpa: f64,
    /// When bonds form (reconstruction). Default: at every new contact.
    pub formation: BondFormation,
}

impl Default for BondLaw {
    fn default() -> Self {
        BondLaw {
            enabled: true,
            neck_radius_d: 0.05,
            strength_gpa: 5.0,
            formation: BondFormation::Contact,
        }
    }
}

/// When a pair bonds (§2.5 reconstruction; issue 13's calibration axis).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BondFormation {
    /// Every unbonded pair that comes into contact bonds, and a pair whose
    /// bond broke bonds again once it has separated and touched again
    /// (MODEL.md §2.5 as written).
    #[default]
    Contact,
    /// Only the contacts of the initial structure are bonded (the grown
    /// agglomerates); no bond forms afterwards.
    Initial,
    /// No bond ever forms: the bond law is on but idle (the same forces as
    /// `bonds.enabled = false`, at the cost of the bond bookkeeping).
    Never,
}

impl BondFormation {
    /// Whether the contacts of the initial state bond (the first force
    /// evaluation, before any time passes).
    pub fn bonds_initial_contacts(self) -> bool {
        self != BondFormation::Never
    }

    /// Whether a pair that comes into contact during the run bonds.
    pub fn bonds_new_contacts(self) -> bool {
        self == BondFormation::Contact
    }

    /// Its name in a spec.
    pub fn name(self) -> &'static str {
        match self {
            BondFormation::Contact => "contact",
            BondFormation::Initial => "initial",
            BondFormation::Never => "never",
        }
    }
}

/// The five interaction laws of §2, each switchable.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Laws {
    pub elastic: ElasticLaw,
    pub viscous: Switch,
    pub friction: Switch,
    pub hamaker: HamakerLaw,
    pub bonds: BondLaw,
}

/// The physical model: material and laws.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelParams {
    pub material: Material,
    pub laws: Laws,
}

/// How often a job records a sample (§3: block averages between samples).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sampling {
    /// Interval of the linear grid of the preliminary relaxation, ns.
    pub pre_relax_interval_ns: f64,
    /// Density step of the compression grid (Δρ ≤ 0.001 resolves the fits).
    pub density_step: f64,
    /// First time of the logarithmic grid of the post-relaxation, ns.
    pub post_relax_first_ns: f64,
    /// Points per decade of the logarithmic grid of the post-relaxation.
    pub post_relax_per_decade: u32,
}

impl Default for Sampling {
    fn default() -> Self {
        Sampling {
            pre_relax_interval_ns: 0.1,
            density_step: 0.001,
            post_relax_first_ns: 0.001,
            post_relax_per_decade: 20,
        }
    }
}

/// The generator of the initial structure (MODEL.md §3.1 and its
/// reconstruction), or a file made elsewhere.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialStructure {
    /// The study's structure: one connected random tree of particles at the
    /// bond distance (`init::grow_tree`); every contact of it is bonded.
    #[default]
    Tree,
    /// Random sequential addition: non-overlapping disks placed one at a
    /// time at uniform random positions (`init::random_sequential_addition`);
    /// no particle touches another, so the structure has no contacts and no
    /// bonds until the attraction brings particles together. Its jamming
    /// limit is an area fraction of 0.547.
    Rsa,
    /// Positions read from a file (`{"file": "PATH"}` in a spec: a LAMMPS
    /// data file, `atom_style sphere`, or a CSV; see `structure_io`). Its
    /// cell sets the initial density; its content, not its path, is part of
    /// the job's identity.
    File(StructureFile),
}

/// An initial structure read from a file. The sweep layer reads, checks and
/// hashes it ([`crate::structure_io::load`]); the engine only takes what was
/// loaded.
#[derive(Clone, Default, Serialize, Deserialize)]
#[serde(from = "StructureFileRepr")]
pub struct StructureFile {
    /// Where it was read, `{seed}` replaced by the job's seed (not part of
    /// the identity: the same content elsewhere is the same job).
    #[serde(skip_serializing_if = "String::is_empty")]
    pub path: String,
    /// BLAKE3 of the file's bytes, hex.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub blake3: String,
    /// The positions, once loaded (never serialised).
    #[serde(skip)]
    pub loaded: Option<std::sync::Arc<crate::engine::Structure>>,
}

/// A spec writes `{"file": "PATH"}`; a stored job `{"file": {"path": …, "blake3": …}}`.
#[derive(Deserialize)]
#[serde(untagged)]
enum StructureFileRepr {
    Path(String),
    Full(StructureFileFields),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StructureFileFields {
    #[serde(default)]
    path: String,
    #[serde(default)]
    blake3: String,
}

impl From<StructureFileRepr> for StructureFile {
    fn from(r: StructureFileRepr) -> Self {
        let (path, blake3) = match r {
            StructureFileRepr::Path(path) => (path, String::new()),
            StructureFileRepr::Full(f) => (f.path, f.blake3),
        };
        StructureFile {
            path,
            blake3,
            loaded: None,
        }
    }
}

impl PartialEq for StructureFile {
    fn eq(&self, other: &Self) -> bool {
        self.path == other.path && self.blake3 == other.blake3
    }
}

impl std::fmt::Debug for StructureFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StructureFile")
            .field("path", &self.path)
            .field("blake3", &self.blake3)
            .field("loaded", &self.loaded.as_ref().map(|s| s.x.len()))
            .finish()
    }
}

impl InitialStructure {
    /// Its name in a spec (`file` for a file).
    pub fn name(&self) -> &'static str {
        match self {
            InitialStructure::Tree => "tree",
            InitialStructure::Rsa => "rsa",
            InitialStructure::File(_) => "file",
        }
    }

    /// The densest initial structure this generator reaches in a bounded
    /// number of attempts.
    pub fn max_density(&self) -> f64 {
        match self {
            // Hexagonal packing.
            InitialStructure::Tree | InitialStructure::File(_) => 0.9069,
            // Below RSA's jamming limit 0.547, where the attempts needed per
            // placed disk diverge.
            InitialStructure::Rsa => 0.53,
        }
    }
}

/// Limits beyond which a job is declared unstable and stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Largest admissible overlap h/d. Default 0.25.
    pub max_overlap_d: f64,
    /// Largest admissible mean kinetic energy per particle (translation +
    /// rotation), in units of E d³. Default 1e−3 (an r.m.s. speed near 600 m/s
    /// for alumina at d = 10 nm, far beyond anything the protocol produces).
    pub max_kinetic_energy: f64,
    /// Largest admissible relative imbalance of the energy ledger,
    /// |W − ΔE − D| over the largest of |W|, D and |E| (docs/MODEL.md §7),
    /// checked at every sample. Default 0.2: a dashpot the explicit step
    /// does not resolve books 100 % (issue 32), while the model's own
    /// unbooked term, incremental Mindlin's stiffening, reaches −5 % at some
    /// sample of a sticky scene (μ = 2) and 0.4 % in the study's v1 job
    /// (docs/stability.md: the scenes it stops).
    pub max_ledger_imbalance: f64,
}

/// The default of [`Limits::max_ledger_imbalance`].
pub const DEFAULT_MAX_LEDGER_IMBALANCE: f64 = 0.2;

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_overlap_d: 0.25,
            max_kinetic_energy: 1e-3,
            max_ledger_imbalance: DEFAULT_MAX_LEDGER_IMBALANCE,
        }
    }
}

/// The protocol of one job (§3) and its numerics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Protocol {
    /// How the initial structure is made (reconstruction; issue 13's
    /// calibration axis). Default: the study's random tree.
    pub initial_structure: InitialStructure,
    /// Density (area fraction) of the initial structure, ρ₀.
    pub initial_density: f64,
    /// Density at which compression stops, exactly.
    pub target_density: f64,
    /// How the compression's steps meet the target density: "uniform" (the
    /// default: every step of the same strain, within 1/(2n) of ε) or
    /// "shortened" (steps of ε, the last one shortened: model versions up
    /// to 4).
    pub compression_steps: super::schedule::CompressionSteps,
    /// Duration of the preliminary relaxation at fixed cell, ns.
    pub pre_relax_ns: f64,
    /// Duration of the post-compression relaxation at fixed cell, ns.
    pub post_relax_ns: f64,
    /// Time step as a multiple of the time unit T.
    pub dt_factor: f64,
    /// Verlet-list skin, in units of d (a speed knob: it changes results only
    /// in the last bits, through the order in which the kernel sums forces).
    /// The list is rebuilt only when it must be (an exact criterion), so a small
    /// skin costs rebuilds and saves pairs that do not touch. A whole v1 job of
    /// 1000 particles, full model, costs about the same for 0.1, 0.05 and 0.02 d
    /// (26.9, 27.6, 28.1–31.4 ns per particle-step, within this machine's
    /// noise); hot scenes held at fixed cell (the `step` benchmarks) are slower
    /// at 0.02 (36.3 against 29.0 for the full model at ρ = 0.9): 0.05 d.
    pub skin_d: f64,
    pub sampling: Sampling,
    pub limits: Limits,
}

impl Default for Protocol {
    fn default() -> Self {
        Protocol {
            initial_structure: InitialStructure::Tree,
            initial_density: 0.5,
            target_density: 0.95,
            compression_steps: super::schedule::CompressionSteps::Uniform,
            pre_relax_ns: 10.0,
            post_relax_ns: 30.0,
            dt_factor: 0.04,
            skin_d: 0.05,
            sampling: Sampling::default(),
            limits: Limits::default(),
        }
    }
}

/// Everything that determines one job's trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobParams {
    pub model: ModelParams,
    pub protocol: Protocol,
    /// Number of particles N.
    pub particles: usize,
    /// Relative shrink of the cell side per step, ε (strain rate v = 2ε/dt).
    pub strain_per_step: f64,
    /// Seed of the initial structure.
    pub seed: u64,
}

/// The study's five rates (MODEL.md §3.3): name and strain per step.
pub const STUDY_RATES: [(&str, f64); 5] = [
    ("v1", 1e-5),
    ("v2", 1e-6),
    ("v3", 1e-7),
    ("v4", 1e-8),
    ("v5", 1e-9),
];

/// Strain per step of a named study rate (`v1` … `v5`).
pub fn study_rate(name: &str) -> Option<f64> {
    STUDY_RATES
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|(_, e)| *e)
}

impl Material {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f| join(prefix, f);
        check(
            &p("young_modulus_gpa"),
            (1e-3..=1e4).contains(&self.young_modulus_gpa),
            "in [1e-3, 1e4] (GPa: from soft gels to ten times diamond)",
            self.young_modulus_gpa,
        )?;
        check(
            &p("poisson_ratio"),
            self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5,
            "in (-1, 0.5)",
            self.poisson_ratio,
        )?;
        check(
            &p("density_kg_m3"),
            (10.0..=1e5).contains(&self.density_kg_m3),
            "in [10, 1e5] (kg/m^3: from aerogels to five times osmium)",
            self.density_kg_m3,
        )?;
        check(
            &p("diameter_nm"),
            (0.1..=1e6).contains(&self.diameter_nm),
            "in [0.1, 1e6] (nm: from an atom to a millimetre)",
            self.diameter_nm,
        )?;
        check(
            &p("shear_viscosity_pa_s"),
            (0.0..=1e9).contains(&self.shear_viscosity_pa_s),
            "in [0, 1e9] (Pa s: from none to a glass near its softening point)",
            self.shear_viscosity_pa_s,
        )?;
        check(
            &p("friction_coefficient"),
            (0.0..=1e6).contains(&self.friction_coefficient),
            "in [0, 1e6] (above a few, a stand-in for contacts that never slide)",
            self.friction_coefficient,
        )
    }
}

impl ModelParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        self.material.validate(&join(prefix, "material"))?;
        let laws = join(prefix, "laws");
        let l = &self.laws;
        check(
            &join(&laws, "elastic.c_h"),
            (0.0..=1e3).contains(&l.elastic.c_h),
            "in [0, 1e3]",
            l.elastic.c_h,
        )?;
        if l.viscous.enabled && self.material.poisson_ratio == 0.0 {
            return Err(ParamError {
                path: join(prefix, "material.poisson_ratio"),
                expected: "non-zero when the viscous law is on (A ∝ 1/ν²)".into(),
                found: "0".into(),
            });
        }
        let h = &l.hamaker;
        check(
            &join(&laws, "hamaker.constant_j"),
            (0.0..=1e-17).contains(&h.constant_j),
            "in [0, 1e-17] (J: about 2,500 kT at room temperature; real solids stay below 5e-19)",
            h.constant_j,
        )?;
        check(
            &join(&laws, "hamaker.min_gap_nm"),
            h.min_gap_nm > 0.0 && h.min_gap_nm < h.cutoff_gap_d * self.material.diameter_nm,
            "> 0 (nm) and below the cutoff gap",
            h.min_gap_nm,
        )?;
        check(
            &join(&laws, "hamaker.cutoff_gap_d"),
            h.cutoff_gap_d > 0.0 && h.cutoff_gap_d <= 2.0,
            "in (0, 2] (units of d)",
            h.cutoff_gap_d,
        )?;
        let b = &l.bonds;
        check(
            &join(&laws, "bonds.neck_radius_d"),
            b.neck_radius_d > 0.0 && b.neck_radius_d < 0.5,
            "in (0, 0.5) (units of d)",
            b.neck_radius_d,
        )?;
        check(
            &join(&laws, "bonds.strength_gpa"),
            b.strength_gpa > 0.0 && b.strength_gpa <= 1e4,
            "in (0, 1e4] (GPa)",
            b.strength_gpa,
        )
    }
}

impl Protocol {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f| join(prefix, f);
        let densest = self.initial_structure.max_density();
        check(
            &p("initial_density"),
            self.initial_density > 0.0 && self.initial_density < densest,
            &match self.initial_structure {
                InitialStructure::Tree | InitialStructure::File(_) => {
                    format!("in (0, {densest}) (area fraction below hexagonal packing)")
                }
                InitialStructure::Rsa => format!(
                    "in (0, {densest}) for initial_structure = \"rsa\" (random sequential addition jams at 0.547)"
                ),
            },
            self.initial_density,
        )?;
        check(
            &p("target_density"),
            self.target_density > self.initial_density && self.target_density < 1.2,
            &format!(
                "above initial_density ({}) and below 1.2",
                self.initial_density
            ),
            self.target_density,
        )?;
        check(
            &p("pre_relax_ns"),
            self.pre_relax_ns >= 0.0,
            ">= 0 (ns)",
            self.pre_relax_ns,
        )?;
        check(
            &p("post_relax_ns"),
            self.post_relax_ns >= 0.0,
            ">= 0 (ns)",
            self.post_relax_ns,
        )?;
        check(
            &p("dt_factor"),
            self.dt_factor > 0.0 && self.dt_factor <= 10.0,
            "in (0, 10] (units of T)",
            self.dt_factor,
        )?;
        check(
            &p("skin_d"),
            self.skin_d > 0.0 && self.skin_d <= 2.0,
            "in (0, 2] (units of d)",
            self.skin_d,
        )?;
        let s = &self.sampling;
        check(
            &p("sampling.pre_relax_interval_ns"),
            s.pre_relax_interval_ns > 0.0,
            "> 0 (ns)",
            s.pre_relax_interval_ns,
        )?;
        check(
            &p("sampling.density_step"),
            (1e-6..=0.1).contains(&s.density_step),
            "in [1e-6, 0.1]",
            s.density_step,
        )?;
        check(
            &p("sampling.post_relax_first_ns"),
            s.post_relax_first_ns > 0.0,
            "> 0 (ns)",
            s.post_relax_first_ns,
        )?;
        check(
            &p("sampling.post_relax_per_decade"),
            s.post_relax_per_decade >= 1 && s.post_relax_per_decade <= 1000,
            "in [1, 1000]",
            s.post_relax_per_decade as f64,
        )?;
        check(
            &p("limits.max_overlap_d"),
            self.limits.max_overlap_d > 0.0 && self.limits.max_overlap_d < 1.0,
            "in (0, 1) (units of d)",
            self.limits.max_overlap_d,
        )?;
        check(
            &p("limits.max_kinetic_energy"),
            self.limits.max_kinetic_energy > 0.0 && self.limits.max_kinetic_energy <= 1.0,
            "in (0, 1] (units of E d^3 per particle: 1 is the elastic energy of a particle squeezed by half)",
            self.limits.max_kinetic_energy,
        )?;
        check(
            &p("limits.max_ledger_imbalance"),
            self.limits.max_ledger_imbalance > 0.0 && self.limits.max_ledger_imbalance <= 10.0,
            "in (0, 10] (a fraction of the energy that flowed: 0.2 is 20 %; 10 turns the check off in practice)",
            self.limits.max_ledger_imbalance,
        )
    }
}

/// The largest strain per step a job may ask for (exclusive): beyond it the
/// affine shrink of one step is a percent of the cell.
pub const MAX_STRAIN_PER_STEP: f64 = 1e-2;

/// The bound on a strain per step, the one place it is written: `e` in
/// (0, MAX_STRAIN_PER_STEP), else an error at `strain_per_step`.
pub fn check_strain_per_step(e: f64) -> Result<(), ParamError> {
    check(
        "strain_per_step",
        e > 0.0 && e < MAX_STRAIN_PER_STEP,
        &format!("in (0, {MAX_STRAIN_PER_STEP:e})"),
        e,
    )
}

/// The most steps one phase may plan: 1e12 (at 19 ns per particle-step, 220
/// CPU-days for N = 1000). Beyond it a job is a typo, not a study.
pub const MAX_PHASE_STEPS: f64 = 1e12;
/// The most samples one phase may plan (a job's rows must fit a database).
pub const MAX_PHASE_SAMPLES: f64 = 1e6;

impl JobParams {
    /// Refuse phases that no machine could run and sampling grids that no
    /// database could hold, with the time step these parameters give.
    fn validate_cost(&self) -> Result<(), ParamError> {
        let p = &self.protocol;
        let dt_ns = p.dt_factor * super::units::Units::of(&self.model.material).time_ns();
        let max_ns = MAX_PHASE_STEPS * dt_ns;
        let phase = |path: &str, ns: f64| {
            check(
                path,
                ns / dt_ns <= MAX_PHASE_STEPS,
                &format!(
                    "at most {MAX_PHASE_STEPS:e} steps of {dt_ns:.4e} ns, i.e. <= {max_ns:.4e} ns"
                ),
                ns,
            )
        };
        phase("protocol.pre_relax_ns", p.pre_relax_ns)?;
        phase("protocol.post_relax_ns", p.post_relax_ns)?;
        let s = &p.sampling;
        let samples = |path: &str, count: f64, found: f64, what: &str| {
            check(
                path,
                count <= MAX_PHASE_SAMPLES,
                &format!(
                    "at most {MAX_PHASE_SAMPLES:e} samples per phase ({what} gives {count:.3e})"
                ),
                found,
            )
        };
        samples(
            "protocol.sampling.pre_relax_interval_ns",
            p.pre_relax_ns / s.pre_relax_interval_ns.max(dt_ns),
            s.pre_relax_interval_ns,
            "pre_relax_ns / this",
        )?;
        samples(
            "protocol.sampling.density_step",
            (p.target_density - p.initial_density) / s.density_step,
            s.density_step,
            "(target_density - initial_density) / this",
        )?;
        let decades = (p.post_relax_ns / s.post_relax_first_ns).max(1.0).log10();
        samples(
            "protocol.sampling.post_relax_per_decade",
            decades * s.post_relax_per_decade as f64,
            s.post_relax_per_decade as f64,
            "log10(post_relax_ns / post_relax_first_ns) × this",
        )?;
        // Compression from ρ₀ to ρ₁ at strain ε per step: ln √(ρ₁/ρ₀) / ε steps.
        let compression = 0.5 * (p.target_density / p.initial_density).ln() / self.strain_per_step;
        check(
            "strain_per_step",
            compression <= MAX_PHASE_STEPS,
            &format!(
                "a compression of at most {MAX_PHASE_STEPS:e} steps (ln sqrt(target/initial) / this = {compression:.3e})"
            ),
            self.strain_per_step,
        )
    }

    /// The study's job at the given rate and seed, with every default of MODEL.md.
    pub fn study(strain_per_step: f64, seed: u64) -> Self {
        JobParams {
            model: ModelParams::default(),
            protocol: Protocol::default(),
            particles: 1000,
            strain_per_step,
            seed,
        }
    }

    /// The canonical bytes of these parameters that a job's identity hashes
    /// (its id, and the checkpoint's guard): the JSON of every field in
    /// declaration order, floats in shortest round-trip form. A field added
    /// after MODEL_VERSION 4 enters only when it is not at its default
    /// (`protocol.initial_structure` = `tree`), so the jobs that existed before
    /// it keep their ids and their stored results.
    pub fn identity_bytes(&self) -> Vec<u8> {
        match &self.protocol.initial_structure {
            // The field is the protocol's first, and compact JSON has exactly
            // one such key: removing it gives the bytes of version 4.
            InitialStructure::Tree => serde_json::to_string(self)
                .expect("params serialise")
                .replacen(
                    r#""protocol":{"initial_structure":"tree","#,
                    r#""protocol":{"#,
                    1,
                )
                .into_bytes(),
            InitialStructure::Rsa => serde_json::to_vec(self).expect("params serialise"),
            // The content's hash, not the path.
            InitialStructure::File(f) => {
                let mut anonymous = self.clone();
                anonymous.protocol.initial_structure = InitialStructure::File(StructureFile {
                    path: String::new(),
                    blake3: f.blake3.clone(),
                    loaded: None,
                });
                serde_json::to_vec(&anonymous).expect("params serialise")
            }
        }
    }

    /// The canonical bytes of what a job's *prefix* depends on: its initial
    /// structure and preliminary relaxation (MODEL.md §3.1–3.2), the same for
    /// every rate of a seed and scene. They are [`identity_bytes`](Self::identity_bytes)
    /// with every field that acts only from the compression on set to zero:
    /// the strain per step, the target density, the post-relaxation's length
    /// and the compression's and post-relaxation's sampling grids.
    pub fn prefix_identity_bytes(&self) -> Vec<u8> {
        let mut prefix = self.clone();
        prefix.strain_per_step = 0.0;
        let p = &mut prefix.protocol;
        p.target_density = 0.0;
        p.post_relax_ns = 0.0;
        p.sampling.density_step = 0.0;
        p.sampling.post_relax_first_ns = 0.0;
        p.sampling.post_relax_per_decade = 0;
        prefix.identity_bytes()
    }

    /// Check every field; the first bad one is reported with its path.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.model.validate("model")?;
        self.protocol.validate("protocol")?;
        check(
            "particles",
            self.particles >= 2 && self.particles <= 10_000_000,
            "in [2, 1e7]",
            self.particles as f64,
        )?;
        check_strain_per_step(self.strain_per_step)?;
        self.validate_cost()?;
        if let Some(why) = super::dashpots::refusal(&self.model, &self.protocol) {
            return Err(ParamError {
                path: "model.material.shear_viscosity_pa_s".into(),
                expected: format!("a viscosity the time step resolves: {why}"),
                found: format!("{}", self.model.material.shear_viscosity_pa_s),
            });
        }
        Ok(())
    }
}
