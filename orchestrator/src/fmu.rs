//! `rubsim fmu SCENARIO --out plant.fmu`: the plant as an FMI 3.0 Co-Simulation FMU archive
//! (docs/fmu.md). The archive holds `modelDescription.xml` (from the `rubsim-fmu` crate's
//! variable definitions and the scenario's timing), the library built beside this executable as
//! `binaries/x86_64-linux/rubsim_plant_fmu.so`, and the resolved scenario as
//! `resources/scenario.toml`, which the FMU reads while its `scenario` parameter is empty.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use plant::scenario::Scenario;
use plant_fmu::description::{model_description_xml, ScenarioTiming, MODEL_IDENTIFIER};
use plant_fmu::session::RESOURCE_SCENARIO;
use zip::write::SimpleFileOptions;
use zip::CompressionMethod;

/// The platform folder of the FMI 3.0 standard for this build's target (x86_64-linux, …).
fn platform_folder() -> String {
    format!("{}-{}", std::env::consts::ARCH, std::env::consts::OS)
}

/// The FMU library's file name on this platform, as cargo writes it.
fn library_file_name() -> String {
    format!("{}{MODEL_IDENTIFIER}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX)
}

/// The FMU library of this build: in the target profile directory of the running `rubsim`
/// (target/debug or target/release), where `cargo build` puts both.
pub fn built_library() -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot locate the rubsim executable")?;
    let dir = exe.parent().context("the rubsim executable has no directory")?;
    let library = dir.join(library_file_name());
    if !library.is_file() {
        anyhow::bail!(
            "the FMU library {} is missing: build it beside this rubsim with `cargo build -p rubsim-fmu` \
             (add --release for a release rubsim), or `cargo build --workspace`",
            library.display()
        );
    }
    Ok(library)
}

/// Writes the archive for the validated scenario `s` with the library `library` to `out`;
/// `resolved` is the scenario's fully resolved TOML (defaults and overrides in).
pub fn write_fmu(s: &Scenario, resolved: &str, library: &Path, out: &Path) -> anyhow::Result<()> {
    let timing = ScenarioTiming {
        name: s.name.clone(),
        dt_plant: s.timing.dt_plant,
        dt_controller: s.timing.dt_controller,
        t_end: s.timing.t_end,
    };
    let xml = model_description_xml(&timing)?;
    let binary = std::fs::read(library).with_context(|| format!("cannot read {}", library.display()))?;
    // Written beside the target and renamed, so a failure never leaves a partial archive at `out`.
    let partial = out.with_extension("fmu.partial");
    let file = std::fs::File::create(&partial).with_context(|| format!("cannot create {}", partial.display()))?;
    let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(file));
    let options = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (format!("binaries/{}/{MODEL_IDENTIFIER}{}", platform_folder(), std::env::consts::DLL_SUFFIX), &binary),
        (format!("resources/{RESOURCE_SCENARIO}"), resolved.as_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).with_context(|| format!("cannot add {name}"))?;
        zip.write_all(bytes).with_context(|| format!("cannot write {name}"))?;
    }
    zip.finish().context("cannot finish the archive")?.flush()?;
    std::fs::rename(&partial, out).with_context(|| format!("cannot move the archive to {}", out.display()))?;
    Ok(())
}
