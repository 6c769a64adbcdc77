//! ParaView frames: VTK XML PolyData (`.vtp`, ASCII) with one vertex per particle, and the
//! `.pvd` time index that lists them.

use std::fmt::Write as _;

/// One particle frame.
pub struct Frame<'a> {
    /// Simulated time (s).
    pub time: f64,
    /// Step number.
    pub step: u64,
    /// The run failed at this step (the last frame of a failed run).
    pub failed: bool,
    /// Positions (m), padded to 3D.
    pub position: &'a [[f64; 3]],
    /// Velocities (m/s), padded to 3D.
    pub velocity: &'a [[f64; 3]],
    /// Gauge pressure (Pa).
    pub pressure: &'a [f64],
    /// Phase index.
    pub phase: &'a [u8],
    /// Free-surface flag.
    pub free_surface: &'a [bool],
    /// Kernel density over the rest density, ρ*/ρ₀ = m n/ρ₀ (Eqs. 6–7; 1 where a particle's
    /// kernel sum is its initial one), at the positions its last pressure equation was
    /// assembled at.
    pub density_ratio: &'a [f64],
}

fn array(
    out: &mut String,
    kind: &str,
    name: &str,
    components: usize,
    values: impl Iterator<Item = String>,
) {
    let _ = write!(
        out,
        "<DataArray type=\"{kind}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"ascii\">"
    );
    for (k, v) in values.enumerate() {
        if k > 0 {
            out.push(' ');
        }
        out.push_str(&v);
    }
    out.push_str("</DataArray>\n");
}

/// The `.vtp` text of a frame.
pub fn vtp(f: &Frame<'_>) -> String {
    let n = f.position.len();
    let mut s = String::with_capacity(n * 120 + 1024);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n<FieldData>\n");
    let _ = writeln!(
        s,
        "<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{:e}</DataArray>",
        f.time
    );
    let _ = writeln!(
        s,
        "<DataArray type=\"Int64\" Name=\"step\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
        f.step
    );
    let _ = writeln!(
        s,
        "<DataArray type=\"UInt8\" Name=\"failed\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
        u8::from(f.failed)
    );
    let _ = writeln!(
        s,
        "</FieldData>\n<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n<PointData Scalars=\"pressure\" Vectors=\"velocity\">"
    );
    array(
        &mut s,
        "Float64",
        "pressure",
        1,
        f.pressure.iter().map(|p| format!("{p:e}")),
    );
    array(
        &mut s,
        "Float64",
        "velocity",
        3,
        f.velocity
            .iter()
            .map(|v| format!("{:e} {:e} {:e}", v[0], v[1], v[2])),
    );
    array(
        &mut s,
        "UInt8",
        "phase",
        1,
        f.phase.iter().map(|p| p.to_string()),
    );
    array(
        &mut s,
        "UInt8",
        "free_surface",
        1,
        f.free_surface.iter().map(|b| u8::from(*b).to_string()),
    );
    array(
        &mut s,
        "Float64",
        "density_ratio",
        1,
        f.density_ratio.iter().map(|n| format!("{n:e}")),
    );
    s.push_str("</PointData>\n<Points>\n");
    array(
        &mut s,
        "Float64",
        "position",
        3,
        f.position
            .iter()
            .map(|v| format!("{:e} {:e} {:e}", v[0], v[1], v[2])),
    );
    s.push_str("</Points>\n<Verts>\n");
    array(
        &mut s,
        "Int64",
        "connectivity",
        1,
        (0..n).map(|i| i.to_string()),
    );
    array(
        &mut s,
        "Int64",
        "offsets",
        1,
        (1..=n).map(|i| i.to_string()),
    );
    s.push_str("</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    s
}

/// The `.pvd` collection of `(time, file relative to the .pvd)` frames.
pub fn pvd(frames: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (t, file) in frames {
        let _ = writeln!(
            s,
            "<DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{file}\"/>"
        );
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_lists_every_particle_and_field() {
        let f = Frame {
            time: 0.5,
            step: 7,
            failed: false,
            position: &[[0.0, 1.0, 0.0], [2.0, 3.0, 0.0]],
            velocity: &[[0.1, 0.0, 0.0], [0.0, -0.2, 0.0]],
            pressure: &[10.0, -5.0],
            phase: &[0, 1],
            free_surface: &[true, false],
            density_ratio: &[1.0, 0.5],
        };
        let s = vtp(&f);
        assert!(s.contains("NumberOfPoints=\"2\""));
        for name in [
            "pressure",
            "velocity",
            "phase",
            "free_surface",
            "density_ratio",
            "connectivity",
            "offsets",
        ] {
            assert!(s.contains(&format!("Name=\"{name}\"")), "{name}");
        }
        assert!(s.contains(">1e1 -5e0</DataArray>"));
        assert!(s.contains(">1 0</DataArray>"));
        assert!(s.contains(">1e0 5e-1</DataArray>"));
        let p = pvd(&[(0.0, "frames/a.vtp".into()), (0.5, "frames/b.vtp".into())]);
        assert_eq!(p.matches("<DataSet").count(), 2);
    }
}
