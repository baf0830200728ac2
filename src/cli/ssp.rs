//! `gyroflex ssp`: package a model and a controller FMU as an SSP 1.0
//! closed loop (`.ssp`, see `package::ssp`).

use crate::model::Model;
use crate::package::ssp::{layout, plant_fmu, Connect, LoopFmus};
use crate::package::{archive, PackageOptions};
use std::path::Path;

/// What `--connect` says: `auto` (match by name, the default) or a
/// connections file.
pub fn connect_of(arg: Option<&str>) -> Result<Connect, String> {
    match arg {
        None | Some("auto") => Ok(Connect::Auto),
        Some(file) => Ok(Connect::File {
            text: std::fs::read_to_string(file)
                .map_err(|e| format!("--connect {file}: cannot read: {e}"))?,
            file: file.to_string(),
        }),
    }
}

/// The options of one `gyroflex ssp` run.
pub struct SspArgs<'a> {
    pub controller: &'a Path,
    pub out: &'a Path,
    pub connect: Option<&'a str>,
    pub stop_time: Option<f64>,
    /// `element.variable=value`, carried in the package.
    pub parameters: &'a [String],
    pub library: Option<&'a Path>,
}

/// Packages `model` (read from `file`, named in errors) with the
/// controller FMU into the `.ssp`; returns a one-line summary.
pub fn run(model: &Model, file: &str, args: &SspArgs) -> Result<String, String> {
    if args.out.extension().is_none_or(|e| e != "ssp") {
        return Err(format!(
            "-o {}: expected a file name ending in .ssp",
            args.out.display()
        ));
    }
    let stop_time = args.stop_time.unwrap_or(model.spec.simulation.t_end);
    if !(stop_time.is_finite() && stop_time > 0.0) {
        return Err(format!("--stop-time {stop_time}: expected a positive time"));
    }
    let connect = connect_of(args.connect)?;
    let controller = std::fs::read(args.controller).map_err(|e| {
        format!(
            "--controller {}: cannot read: {e}",
            args.controller.display()
        )
    })?;
    let opts = PackageOptions {
        library: args.library.map(Path::to_path_buf),
    };
    let (plant, lib) = plant_fmu(model, &opts).map_err(|e| format!("{file}: {e}"))?;
    let fmus = LoopFmus {
        plant: &plant,
        plant_label: format!("{} from {file}", model.name),
        controller: &controller,
        controller_label: args.controller.display().to_string(),
    };
    let entries = layout(model, &fmus, &connect, args.parameters, stop_time)?;
    // The folder of `-o` is made, as `simulate -o` makes its own.
    super::make_parent_dir(args.out).map_err(|e| format!("-o {e}"))?;
    archive::write_zip(args.out, &entries)?;
    Ok(format!(
        "wrote {} (plant {} from {file}, controller {}, library {})",
        args.out.display(),
        model.name,
        args.controller.display(),
        lib.display()
    ))
}
