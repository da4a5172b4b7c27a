//! The one table of controllers: name, what it is, what it commands, and how it is built from a
//! [`ControllerSpec`]. The scenario loader, the CLI (help, `--controller`, `bench`) and the demo
//! all read it; a new controller is one file plus one line here.

use super::{CommandKind, Controller, ControllerSpec, DirectionSource, DlsRmrc, OptionsError, Osc, OscDls, SrOsc, SrRmrc};

/// A boxed controller that can move between threads.
pub type BoxedController = Box<dyn Controller + Send>;

/// One registered controller.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Name, as used by the CLI and scenario files.
    pub name: &'static str,
    /// One line on what it is.
    pub summary: &'static str,
    /// What it commands.
    pub kind: CommandKind,
    /// Builds it from (already validated) options.
    build: fn(&ControllerSpec) -> Result<BoxedController, OptionsError>,
}

/// Every controller, in the order the CLI lists them.
pub const REGISTRY: [Entry; 6] = [
    Entry {
        name: "osc",
        summary: "Khatib's operational space formulation, full task (the paper's plain-inverse baseline)",
        kind: CommandKind::Torque,
        build: |s| Ok(Box::new(Osc::new(s.osc_options()?)?)),
    },
    Entry {
        name: "osc-dls",
        summary: "operational space with a damped inverse (damped least squares baseline)",
        kind: CommandKind::Torque,
        build: |s| Ok(Box::new(OscDls::new(s.osc_dls_options()?)?)),
    },
    Entry {
        name: "sr-osc",
        summary: "the paper's singularity-robust OSC: collapsed task in a region, null motion, catalog directions",
        kind: CommandKind::Torque,
        build: |s| Ok(Box::new(SrOsc::try_new(s.sr_osc_options(DirectionSource::Catalog)?)?)),
    },
    Entry {
        name: "sr-osc-svd",
        summary: "sr-osc with the lost directions from the SVD (σ < σ0) instead of a catalog",
        kind: CommandKind::Torque,
        build: |s| Ok(Box::new(SrOsc::try_new(s.sr_osc_options(DirectionSource::Svd { sigma0: 0.0 })?)?)),
    },
    Entry {
        name: "sr-rmrc",
        summary: "singularity-robust resolved-rate control, region logic of sr-osc",
        kind: CommandKind::Velocity,
        build: |s| Ok(Box::new(SrRmrc::try_new(s.rmrc_options()?)?)),
    },
    Entry {
        name: "dls-rmrc",
        summary: "damped-least-squares resolved-rate control",
        kind: CommandKind::Velocity,
        build: |s| Ok(Box::new(DlsRmrc::new(s.rmrc_options()?)?)),
    },
];

/// The registered names, in [`REGISTRY`] order.
///
/// ```
/// assert!(sroc::control::names().any(|n| n == "sr-osc"));
/// ```
pub fn names() -> impl Iterator<Item = &'static str> {
    REGISTRY.iter().map(|e| e.name)
}

fn known() -> String {
    names().collect::<Vec<_>>().join(", ")
}

impl Entry {
    /// The registered entry of `name`.
    pub fn find(name: &str) -> Result<&'static Entry, OptionsError> {
        REGISTRY.iter().find(|e| e.name == name).ok_or_else(|| OptionsError::UnknownController { name: name.into(), known: known() })
    }
}

/// The controller `spec.name` with the options of `spec` (every value validated, including
/// those the controller has no use for).
///
/// ```
/// use sroc::control::{from_spec, ControllerSpec};
/// let spec = ControllerSpec { name: "osc-dls".into(), lambda: Some(0.1), ..Default::default() };
/// assert_eq!(from_spec(&spec).unwrap().name(), "osc-dls");
/// assert!(from_spec(&ControllerSpec { name: "pid".into(), ..Default::default() }).is_err());
/// ```
pub fn from_spec(spec: &ControllerSpec) -> Result<BoxedController, OptionsError> {
    let entry = Entry::find(&spec.name)?;
    spec.validate()?;
    (entry.build)(spec)
}

/// A controller with default options, by name.
///
/// ```
/// let c = sroc::control::by_name("sr-osc").unwrap();
/// assert_eq!(c.name(), "sr-osc");
/// assert!(sroc::control::by_name("pid").is_err());
/// ```
pub fn by_name(name: &str) -> Result<BoxedController, OptionsError> {
    from_spec(&ControllerSpec { name: name.into(), ..ControllerSpec::default() })
}
