//! Every integration test of cfddem in one binary: linked once (the release profile links with
//! LTO), not once per file. Each file is a module; run one with
//! `cargo test --release --test suite <module>::`.

mod common;
mod shipped;

mod acoustic_interval;
mod case_errors;
mod case_faces;
mod case_files;
mod checkpoint;
mod cli;
mod compare;
mod conservation;
mod contact_impacts;
mod coupled_conservation;
mod coupled_settling;
mod coupling_laws;
mod coupling_periodic;
mod dem_bed_case;
mod dkt;
mod ergun;
mod fluid_single_phase;
mod fluidised_bed;
mod fuzz_case_parser;
mod layering;
mod numerical_faults;
mod open_faces;
mod open_run;
mod openfoam_checkpoint;
mod openfoam_coupled;
mod openfoam_faults;
mod openfoam_graded;
mod openfoam_open_faces;
mod openfoam_solver;
mod outputs;
mod periodic;
mod periodic_suspension;
mod pour;
mod reference_stepper;
mod segregation;
mod ten_cate;
mod wc_open_faces;
