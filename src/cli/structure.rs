//! `sweep structure`: write the initial structure of a job (the grown tree, or
//! random sequential addition) as a LAMMPS data file or CSV, so that other
//! engines start from the same positions (and `simulate --init` or a spec's
//! `initial_structure: {"file": …}` read it back, bit for bit).

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::engine::contact::Coefficients;
use crate::engine::init;
use crate::engine::params::JobParams;
use crate::engine::schedule::side_for_density;
use crate::structure_io;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StructureFormat {
    /// LAMMPS data file, `atom_style sphere`, SI units, z = 0.
    Lammps,
    /// CSV: `# side_nm = L`, then x_nm, y_nm.
    Csv,
}

#[derive(Debug, Args)]
pub struct StructureArgs {
    /// Seed of the initial structure.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = super::seed_number)]
    pub seed: u64,
    /// Number of particles N.
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub particles: usize,
    /// Density (area fraction) of the structure.
    #[arg(long, default_value_t = 0.5)]
    pub density: f64,
    /// Grow without the Hamaker attraction (neighbours exactly touching), as
    /// for a scene without it.
    #[arg(long)]
    pub no_hamaker: bool,
    /// Large-strain correction c_H of the Hertz law, which sets the
    /// equilibrium overlap of the neighbours (as `sweep simulate --c-h`).
    #[arg(long, allow_hyphen_values = true)]
    pub c_h: Option<f64>,
    /// Generator of the initial structure.
    #[arg(long, value_enum, default_value_t = super::Generator::Tree)]
    pub initial_structure: super::Generator,
    #[arg(long, value_enum, default_value_t = StructureFormat::Lammps)]
    pub format: StructureFormat,
    /// Output file (`-`: standard output).
    #[arg(long, allow_hyphen_values = true)]
    pub out: PathBuf,
}

pub fn run(args: &StructureArgs) -> anyhow::Result<()> {
    let mut job = JobParams::study(1e-5, args.seed);
    job.particles = args.particles;
    job.protocol.initial_density = args.density;
    job.protocol.initial_structure = args.initial_structure.into();
    job.model.laws.hamaker.enabled &= !args.no_hamaker;
    if let Some(c_h) = args.c_h {
        job.model.laws.elastic.c_h = c_h;
    }
    let job = crate::engine::ValidParams::new(job).map_err(|e| anyhow::anyhow!("{e}"))?;
    let c = Coefficients::new(&job.model);
    let side = side_for_density(job.particles, args.density);
    let (x, y) = init::build(
        &job.protocol.initial_structure,
        job.particles,
        side,
        1.0 - c.equilibrium_overlap(),
        job.seed,
    )?;
    let units = *job.units();
    let title = format!(
        "sweep initial structure ({}), seed {}, N = {}, density {}",
        job.protocol.initial_structure.name(),
        args.seed,
        args.particles,
        args.density
    );
    let mut w = super::output(&args.out)?;
    match args.format {
        StructureFormat::Lammps => {
            structure_io::write_lammps_data(&mut w, &job, &x, &y, side, &title)?
        }
        StructureFormat::Csv => structure_io::write_csv(&mut w, &job, &x, &y, side, &title)?,
    }
    w.flush()?;
    // The file's own content on stdout stays clean: the summary goes to stderr then.
    let summary = format!(
        "wrote {} particles in a cell of {:.4} nm to {}",
        x.len(),
        units.length_to_nm(side),
        if args.out.as_os_str() == "-" {
            "standard output".into()
        } else {
            args.out.display().to_string()
        }
    );
    if args.out.as_os_str() == "-" {
        errln!("{summary}");
    } else {
        outln!("{summary}");
    }
    Ok(())
}
