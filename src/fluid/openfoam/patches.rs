//! The boundary patch of each box face in the generated OpenFOAM case, and what every field file
//! says on it. cfddemFoam's U is the interstitial velocity and its flux phi = (ε U)_f · S, so a
//! face's superficial flux is ε_b U_b · S:
//!
//! | face            | mesh     | U                         | p_rgh               | epsilon          |
//! |-----------------|----------|---------------------------|---------------------|------------------|
//! | no-slip wall    | wall     | noSlip                    | fixedFluxPressure   | zeroGradient     |
//! | free-slip wall  | wall     | slip                      | fixedFluxPressure   | zeroGradient     |
//! | velocity inlet  | patch    | fixedValue / table        | fixedFluxPressure   | fixedValue 1     |
//! | pressure outlet | patch    | inletOutlet (0 back in)   | fixedValue          | zeroGradient     |
//! | periodic        | cyclic   | cyclic                    | cyclic              | cyclic           |
//!
//! The inlet's ε_b = 1 is the plenum below a distributor, pure liquid: with U_b = U_s the face
//! carries exactly U_s·A of liquid whatever ε is in the cell next to it. The outlet's p_rgh is the
//! face's pressure in cfddemFoam's kinematic p_rgh = (p − p0)/ρ − g·h. The fields cfddemFoam makes
//! itself (the exchange fields, d(ε)/dt, p) take OpenFOAM's `calculated` default, its bodyForce
//! `zeroGradient` (a boundary face's flux sees its cell's force); both become `cyclic` on a cyclic
//! patch by OpenFOAM's constraint rule.

use crate::mesh::Vec3;

/// What the liquid sees at one box face.
#[derive(Clone, Debug, PartialEq)]
pub enum FacePatch {
    NoSlip,
    Slip,
    /// The superficial velocity in time: rows (t, U), linear between rows or held until the next
    /// row (`linear` false); the first row holds before it, the last after it.
    VelocityInlet {
        rows: Vec<(f64, Vec3)>,
        linear: bool,
    },
    /// The face's pressure, Pa (with its hydrostatic part, as cfddem's pressures are).
    PressureOutlet {
        pressure: f64,
    },
    /// One face of a periodic pair.
    Cyclic,
}

impl FacePatch {
    pub fn is_open(&self) -> bool {
        matches!(self, FacePatch::VelocityInlet { .. } | FacePatch::PressureOutlet { .. })
    }
}

/// A number as OpenFOAM reads it back exactly (Rust's shortest round-trip form).
fn num(x: f64) -> String {
    format!("{x:?}")
}

fn vec3(v: Vec3) -> String {
    format!("({} {} {})", num(v[0]), num(v[1]), num(v[2]))
}

/// The rows OpenFOAM's `table` gets for an inlet schedule. Its table interpolates linearly (v1912
/// has linear and spline weights only, and a `coded` function would need wmake at run time), so a
/// step is two rows: the old value until 1e-9 of the interval before the new row's time, the new
/// one from it. A sub-step ending inside that window is the only one that sees a blend.
pub fn inlet_table(rows: &[(f64, Vec3)], linear: bool) -> Vec<(f64, Vec3)> {
    if linear {
        return rows.to_vec();
    }
    let mut out = Vec::with_capacity(2 * rows.len());
    for (i, &(t, u)) in rows.iter().enumerate() {
        if i > 0 {
            let (t0, u0) = rows[i - 1];
            out.push((t - 1e-9 * (t - t0), u0));
        }
        out.push((t, u));
    }
    out
}

/// The patch's `type` (and what else the mesh needs) in blockMeshDict's boundary list;
/// `partner` is the other face of the axis, which a cyclic patch names.
pub fn mesh_entry(patch: &FacePatch, partner: &str) -> String {
    match patch {
        FacePatch::NoSlip | FacePatch::Slip => "        type wall;\n".into(),
        FacePatch::VelocityInlet { .. } | FacePatch::PressureOutlet { .. } => "        type patch;\n".into(),
        FacePatch::Cyclic => format!("        type cyclic;\n        neighbourPatch {partner};\n"),
    }
}

/// U on the patch.
pub fn u_entry(patch: &FacePatch) -> String {
    match patch {
        FacePatch::NoSlip => "        type            noSlip;\n".into(),
        FacePatch::Slip => "        type            slip;\n".into(),
        FacePatch::VelocityInlet { rows, .. } if rows.len() == 1 => format!(
            "        type            fixedValue;\n        value           uniform {};\n",
            vec3(rows[0].1)
        ),
        FacePatch::VelocityInlet { rows, linear } => {
            let table = inlet_table(rows, *linear);
            let mut t = String::from("        type            uniformFixedValue;\n        uniformValue    table\n        (\n");
            for (time, u) in &table {
                t += &format!("            ({} {})\n", num(*time), vec3(*u));
            }
            t + "        );\n"
        }
        FacePatch::PressureOutlet { .. } => {
            "        type            inletOutlet;\n        inletValue      uniform (0 0 0);\n        value           uniform (0 0 0);\n"
                .into()
        }
        FacePatch::Cyclic => "        type            cyclic;\n".into(),
    }
}

/// p_rgh on the patch; `outlet_p_rgh` is the kinematic p_rgh an outlet holds.
pub fn p_rgh_entry(patch: &FacePatch, outlet_p_rgh: f64) -> String {
    match patch {
        FacePatch::PressureOutlet { .. } => format!(
            "        type            fixedValue;\n        value           uniform {};\n",
            num(outlet_p_rgh)
        ),
        FacePatch::Cyclic => "        type            cyclic;\n".into(),
        _ => "        type            fixedFluxPressure;\n        value           uniform 0;\n".into(),
    }
}

/// epsilon on the patch.
pub fn epsilon_entry(patch: &FacePatch) -> String {
    match patch {
        FacePatch::VelocityInlet { .. } => {
            "        type            fixedValue;\n        value           uniform 1;\n".into()
        }
        FacePatch::Cyclic => "        type            cyclic;\n".into(),
        _ => "        type            zeroGradient;\n".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_schedule_becomes_pairs_of_rows_a_hair_apart() {
        let rows = vec![
            (0.0, Vec3::new(0.0, 0.0, 0.002)),
            (1.0, Vec3::new(0.0, 0.0, 0.004)),
            (3.0, Vec3::new(0.0, 0.0, 0.001)),
        ];
        assert_eq!(inlet_table(&rows, true), rows);
        let t = inlet_table(&rows, false);
        assert_eq!(t.len(), 5);
        assert_eq!(t[0], rows[0]);
        assert_eq!(t[1].1, rows[0].1);
        assert!(t[1].0 < 1.0 && 1.0 - t[1].0 <= 1.0e-9 && t[1].0 > 0.0);
        assert_eq!(t[2], rows[1]);
        assert_eq!(t[3].1, rows[1].1);
        assert!(3.0 - t[3].0 <= 2.0e-9 + 1e-15);
        assert_eq!(t[4], rows[2]);
        // Times strictly increasing, as OpenFOAM's table needs.
        assert!(t.windows(2).all(|w| w[1].0 > w[0].0));
    }

    #[test]
    fn every_patch_kind_has_an_entry_for_every_field() {
        let inlet = FacePatch::VelocityInlet {
            rows: vec![(0.0, Vec3::new(0.0, 0.0, 0.005))],
            linear: true,
        };
        assert!(u_entry(&inlet).contains("fixedValue") && u_entry(&inlet).contains("(0.0 0.0 0.005)"));
        assert!(epsilon_entry(&inlet).contains("uniform 1"));
        assert!(p_rgh_entry(&inlet, 0.0).contains("fixedFluxPressure"));
        let ramp = FacePatch::VelocityInlet {
            rows: vec![(0.0, Vec3::zeros()), (0.5, Vec3::new(0.01, 0.0, 0.0))],
            linear: true,
        };
        assert!(u_entry(&ramp).contains("uniformFixedValue") && u_entry(&ramp).contains("(0.5 (0.01 0.0 0.0))"));
        let outlet = FacePatch::PressureOutlet { pressure: 1.0e5 };
        assert!(u_entry(&outlet).contains("inletOutlet"));
        assert!(p_rgh_entry(&outlet, -2.5).contains("fixedValue") && p_rgh_entry(&outlet, -2.5).contains("-2.5"));
        assert!(epsilon_entry(&outlet).contains("zeroGradient"));
        for f in [u_entry, epsilon_entry] {
            assert!(f(&FacePatch::Cyclic).contains("cyclic"));
        }
        assert!(p_rgh_entry(&FacePatch::Cyclic, 0.0).contains("cyclic"));
        assert!(mesh_entry(&FacePatch::Cyclic, "xmax").contains("neighbourPatch xmax"));
        assert!(mesh_entry(&outlet, "zmin").contains("type patch"));
        assert!(mesh_entry(&FacePatch::NoSlip, "zmin").contains("type wall"));
    }
}
