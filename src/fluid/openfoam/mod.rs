pub mod case_dir;
