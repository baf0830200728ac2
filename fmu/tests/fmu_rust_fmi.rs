//! The packaged FMU in a second importer nobody here wrote: the `fmi` crate
//! (rust-fmi), which parses modelDescription.xml with its own schema, loads
//! the binary with libloading and passes a `file://` URL it builds itself.

mod common;

use common::*;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use gyroflex::cli::simulate::output_times;

#[test]
fn rust_fmi_imports_and_runs_every_model_like_the_cli() {
    for path in models() {
        let model = shortened(&path, 0.5);
        let (_, expected) = parse_csv(&cli_csv_as_fmu_steps(&model));
        let u = package(&model);
        let import: Fmi2Import = fmi::import::from_path(&u.fmu).unwrap();
        let md = import.model_description();
        assert_eq!(md.guid, u.guid());
        assert_eq!(md.model_name, model.name);
        let mut inst = import.instantiate_cs("rust-fmi", false, true).unwrap();
        assert_eq!(inst.get_version(), "2.0");
        assert_eq!(inst.get_types_platform(), "default");
        let t_end = model.simulation.t_end;
        inst.setup_experiment(None, 0.0, Some(t_end)).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        let vrs = output_vrs(&model);
        let mut vals = vec![0.0; vrs.len()];
        let times = output_times(0.0, t_end, model.simulation.dt_out);
        for (k, &t) in times.iter().enumerate() {
            if k > 0 {
                inst.do_step(times[k - 1], t - times[k - 1], true).unwrap();
            }
            inst.get_real(&vrs, &mut vals).unwrap();
            let row = &expected[k];
            assert_eq!(row[0], t);
            for (j, v) in vals.iter().enumerate() {
                assert_eq!(
                    v.to_bits(),
                    row[j + 1].to_bits(),
                    "{}: t = {t}",
                    path.display()
                );
            }
        }
        assert_eq!(inst.last_successful_time().unwrap(), t_end);
        assert!(!inst.terminated().unwrap());
        inst.terminate().unwrap();
        // Misuse through this importer is an error too.
        assert!(inst.do_step(t_end, 0.1, true).is_err());
        inst.reset().unwrap();
    }
}
