//! Solver parameters, declared once.
//!
//! The table in the [`params!`] invocation below is the only place a solver parameter is
//! declared: its name, Rust type, default, unit, allowed values ([`Rule`]) and doc text. The
//! macro generates from it the [`Params`] struct, its `Default`, [`Params::validate`], the
//! by-name access [`Params::set`] / [`Params::get`] the front ends use, and the schema
//! [`Params::schema`] that the Python package reads (`rsph.parameter_schema()`) for its
//! defaults, docs, the CLI `--set` help and `meta.json`. Validation happens here and nowhere
//! else; every refusal names the parameter, the value and what is allowed.
//!
//! Adding a parameter is one row in the table (plus its use in the physics). A new type
//! implements [`ParamType`]; a new role selector is one [`selector!`] enum.

use crate::boundary::adami::WallSlip;
use crate::dim::{Bounds, Dim, Dims, Vector, VectorOf};
use crate::error::ConfigError;
use crate::math::{Real, Vec2, Vec3};
use crate::outflow::OpenFaces;
use crate::physics::damping::DampingZone;
use std::fmt;

/// Allowed range of `h_factor = h/dx`.
pub const H_FACTOR_RANGE: (Real, Real) = (1.0, 4.0);
/// Largest number of worker threads.
pub const MAX_THREADS: u64 = 1024;
/// Largest `|gravity|` [m/s²] (about 10⁴ g).
pub const MAX_GRAVITY: Real = 1e5;
/// Largest `β Δt_ac` of a damping zone, with `Δt_ac = cfl h / c0` the acoustic step: the
/// relaxation `du/dt = −β u` must be resolved by the step. A larger β does not damp more — the
/// force condition then shrinks the step until it is resolved (β = 1e12 needed ~1e9 × the
/// steps), so it is refused before the run.
pub const MAX_DAMPING_STEP: Real = 1.0;

/// A parameter value in a form every front end can hold (Python objects, TOML, JSON): what
/// [`Params::set`] takes and [`Params::get`] and the schema's defaults give.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// Python `None`.
    None,
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A real number.
    Float(Real),
    /// A string.
    Str(String),
    /// A sequence.
    List(Vec<ParamValue>),
    /// Anything else, by its `repr` (only ever refused, with that text in the message).
    Other(String),
}

impl ParamValue {
    /// The value as Python's `repr` would write it (for messages).
    pub fn repr(&self) -> String {
        match self {
            Self::None => "None".into(),
            Self::Bool(b) => if *b { "True" } else { "False" }.into(),
            Self::Int(i) => i.to_string(),
            Self::Float(x) => py_float_repr(*x),
            Self::Str(s) => format!("'{s}'"),
            Self::List(v) => {
                let items: Vec<String> = v.iter().map(Self::repr).collect();
                format!("[{}]", items.join(", "))
            }
            Self::Other(r) => r.clone(),
        }
    }
}

/// `x` as Python's `repr(float)` writes it (`1.0`, `nan`, `inf`).
fn py_float_repr(x: Real) -> String {
    if x.is_finite() && x.fract() == 0.0 && x.abs() < 1e16 {
        format!("{x:.1}")
    } else {
        fmt_real(x)
    }
}

/// `x` for messages: Rust's shortest round-trip form, with `nan`/`inf` spelled as in Python.
pub fn fmt_real(x: Real) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else if x != 0.0 && !(1e-5..1e16).contains(&x.abs()) {
        // 1e300, not 300 digits (Python's repr switches to exponents at the same bounds)
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// What values a parameter allows. The same rule checks a value, words the refusal and gives
/// the schema's `allowed` text, so message and documentation cannot drift apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Any value of the parameter's type (for reals: any finite number).
    Any,
    /// A finite number `> 0`.
    Positive,
    /// A finite number `>= 0`.
    NonNegative,
    /// A number in `[lo, hi]`.
    Closed(Real, Real),
    /// A number in `(lo, hi]`.
    LeftOpen(Real, Real),
    /// An integer in `[lo, hi]`.
    Count(u64, u64),
    /// A pair `(lo, hi)` with `0 < lo < 1 < hi`.
    Band,
    /// A box `[xmin, ymin, xmax, ymax]` with `xmin < xmax`, `ymin < ymax` (3D:
    /// `[xmin, ymin, zmin, xmax, ymax, zmax]`, also `zmin < zmax`).
    Box,
    /// Damping zones: thickness `> 0`, `β ≥ 0`, unit normal.
    Zones,
    /// A vector of finite components with `|v| ≤ max`.
    MaxNorm(Real),
}

impl Rule {
    /// The schema's `allowed` text.
    pub fn allowed(&self) -> String {
        match *self {
            Rule::Any => String::new(),
            Rule::Positive => "> 0".into(),
            Rule::NonNegative => ">= 0".into(),
            Rule::Closed(lo, hi) => format!("[{lo}, {hi}]"),
            Rule::LeftOpen(lo, hi) => format!("({lo}, {hi}]"),
            Rule::Count(lo, hi) => format!("{lo} to {hi}"),
            Rule::Band => "0 < lo < 1 < hi".into(),
            Rule::Box => "xmin < xmax, ymin < ymax (3D: also zmin < zmax)".into(),
            Rule::Zones => "thickness > 0, beta >= 0, unit normal".into(),
            Rule::MaxNorm(max) => format!("finite, |v| <= {}", fmt_real(max)),
        }
    }

    /// Whether the real number `x` satisfies the rule (rules that are not about one real
    /// number accept any).
    fn admits(&self, x: Real) -> bool {
        match *self {
            Rule::Positive => x > 0.0,
            Rule::NonNegative => x >= 0.0,
            Rule::Closed(lo, hi) => x >= lo && x <= hi,
            Rule::LeftOpen(lo, hi) => x > lo && x <= hi,
            _ => true,
        }
    }

    /// The refusal of the real number `x`.
    fn refuse(&self, name: &str, x: Real) -> ConfigError {
        let need = match *self {
            Rule::Positive => "must be a finite number > 0".to_string(),
            Rule::NonNegative => "must be a finite number >= 0".to_string(),
            other => format!("allowed range is {}", other.allowed()),
        };
        ConfigError::new(name, format!("got {}; {need}", fmt_real(x)))
    }
}

/// A type a parameter can have: conversion from and to [`ParamValue`] (refusing a value of
/// the wrong kind) and the check of a [`Rule`].
pub trait ParamType: Sized {
    /// The type as the schema names it (Python spelling).
    fn type_name() -> String;
    /// Reads `v`; the error names `name` and the expected type.
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError>;
    /// The value as a [`ParamValue`].
    fn to_value(&self) -> ParamValue;
    /// Checks `rule`; the error names `name`, the value and what is allowed.
    fn check(&self, name: &str, rule: &Rule) -> Result<(), ConfigError>;
    /// The allowed values, for the schema.
    fn allowed(rule: &Rule) -> String {
        rule.allowed()
    }
    /// The allowed names of a selector (empty otherwise).
    fn choices() -> &'static [&'static str] {
        &[]
    }
}

fn wrong_type(name: &str, v: &ParamValue, expected: &str) -> ConfigError {
    ConfigError::new(name, format!("got {}; must be {expected}", v.repr()))
}

fn check_real(name: &str, x: Real, rule: &Rule) -> Result<(), ConfigError> {
    if !x.is_finite() {
        return Err(ConfigError::new(
            name,
            format!("got {}; must be finite", fmt_real(x)),
        ));
    }
    if !rule.admits(x) {
        return Err(rule.refuse(name, x));
    }
    Ok(())
}

impl ParamType for Real {
    fn type_name() -> String {
        "float".into()
    }
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
        match *v {
            ParamValue::Float(x) => Ok(x),
            ParamValue::Int(i) => Ok(i as Real),
            _ => Err(wrong_type(name, v, "a real number")),
        }
    }
    fn to_value(&self) -> ParamValue {
        ParamValue::Float(*self)
    }
    fn check(&self, name: &str, rule: &Rule) -> Result<(), ConfigError> {
        check_real(name, *self, rule)
    }
}

impl ParamType for Option<Real> {
    fn type_name() -> String {
        "float | None".into()
    }
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
        match v {
            ParamValue::None => Ok(None),
            _ => Real::from_value(name, v).map(Some),
        }
    }
    fn to_value(&self) -> ParamValue {
        self.map_or(ParamValue::None, ParamValue::Float)
    }
    fn check(&self, name: &str, rule: &Rule) -> Result<(), ConfigError> {
        self.map_or(Ok(()), |x| check_real(name, x, rule))
    }
    fn allowed(rule: &Rule) -> String {
        // What None means is the parameter's own (its doc): the integrator's CFL number, no
        // symmetry plane.
        match rule.allowed().as_str() {
            "" => "a finite number, or None".into(),
            r => format!("{r}, or None"),
        }
    }
}

/// A real-number argument that is not a solver parameter (an end time, a radius): read and
/// checked like one, with the same messages.
pub fn real_arg(name: &str, v: &ParamValue, rule: Rule) -> Result<Real, ConfigError> {
    let x = Real::from_value(name, v)?;
    x.check(name, &rule)?;
    Ok(x)
}

/// `N` reals from a sequence; element `k` is named `name[k]`.
fn reals<const N: usize>(name: &str, v: &ParamValue) -> Result<[Real; N], ConfigError> {
    let ParamValue::List(items) = v else {
        return Err(wrong_type(name, v, &format!("a sequence of {N} numbers")));
    };
    if items.len() != N {
        return Err(ConfigError::new(
            name,
            format!("got {} values; must be {N} numbers", items.len()),
        ));
    }
    let mut out = [0.0; N];
    for (k, item) in items.iter().enumerate() {
        out[k] = Real::from_value(&format!("{name}[{k}]"), item)?;
    }
    Ok(out)
}

/// Every component finite; component `k` is named `name[k]`.
fn check_finite(name: &str, xs: &[Real]) -> Result<(), ConfigError> {
    for (k, &x) in xs.iter().enumerate() {
        check_real(&format!("{name}[{k}]"), x, &Rule::Any)?;
    }
    Ok(())
}

fn reals_value(xs: &[Real]) -> ParamValue {
    ParamValue::List(xs.iter().map(|&x| ParamValue::Float(x)).collect())
}

/// Up to eight real numbers: the value of a parameter whose size follows the dimension
/// ([`Gravity`], [`Domain`], [`Zone`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reals {
    len: usize,
    v: [Real; 8],
}

impl Reals {
    /// The numbers `xs` (at most eight; panics beyond, a programming error).
    pub fn new(xs: &[Real]) -> Self {
        assert!(xs.len() <= 8, "at most 8 numbers");
        let mut v = [0.0; 8];
        v[..xs.len()].copy_from_slice(xs);
        Self { len: xs.len(), v }
    }

    /// The numbers.
    pub fn as_slice(&self) -> &[Real] {
        &self.v[..self.len]
    }

    /// The vector of dimension `N` made of the numbers `from..from + N`.
    fn vector<const N: usize>(&self, from: usize) -> VectorOf<N>
    where
        Dims<N>: Dim,
    {
        VectorOf::<N>::from_fn(|a| self.v[from + a])
    }
}

/// A real sequence of one of the lengths `allowed` (the message names the first as the 2D
/// length, the second as the 3D one).
fn reals_of(
    name: &str,
    v: &ParamValue,
    allowed: [usize; 2],
    what: &str,
) -> Result<Reals, ConfigError> {
    let ParamValue::List(items) = v else {
        return Err(wrong_type(
            name,
            v,
            &format!(
                "a sequence of {} numbers ({} in 3D)",
                allowed[0], allowed[1]
            ),
        ));
    };
    if !allowed.contains(&items.len()) {
        return Err(ConfigError::new(
            name,
            format!(
                "got {} values; must be {} numbers{what} ({} in 3D)",
                items.len(),
                allowed[0],
                allowed[1]
            ),
        ));
    }
    let mut out = [0.0; 8];
    for (k, item) in items.iter().enumerate() {
        out[k] = Real::from_value(&format!("{name}[{k}]"), item)?;
    }
    Ok(Reals::new(&out[..items.len()]))
}

macro_rules! reals_newtype {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name(pub Reals);

        impl<const K: usize> From<[Real; K]> for $name {
            fn from(a: [Real; K]) -> Self {
                Self(Reals::new(&a))
            }
        }

        impl $name {
            /// The numbers.
            pub fn as_slice(&self) -> &[Real] {
                self.0.as_slice()
            }
        }
    };
}

reals_newtype!(
    /// Gravity: `(gx, gy)` in 2D, `(gx, gy, gz)` in 3D (y up).
    Gravity
);
reals_newtype!(
    /// The domain box: `[xmin, ymin, xmax, ymax]` in 2D, `[xmin, ymin, zmin, xmax, ymax, zmax]`
    /// in 3D.
    Domain
);
reals_newtype!(
    /// A damping zone: `(x, y, nx, ny, thickness, beta)` in 2D, `(x, y, z, nx, ny, nz,
    /// thickness, beta)` in 3D (a point on the wall face, the unit normal into the fluid, the
    /// thickness [m], the rate β [1/s]).
    Zone
);

impl From<Vec2> for Gravity {
    fn from(g: Vec2) -> Self {
        Self(Reals::new(&g.to_array()))
    }
}

impl From<Vec3> for Gravity {
    fn from(g: Vec3) -> Self {
        Self(Reals::new(&g.to_array()))
    }
}

/// The default gravity in 2D, `(0, −9.81)`; in 3D `(0, −9.81, 0)` (y up).
pub const DEFAULT_GRAVITY: [Real; 2] = [0.0, -9.81];

impl Gravity {
    /// `|g|` (`hypot`, no overflow of the squares).
    pub fn norm(&self) -> Real {
        self.as_slice().iter().fold(0.0, |n: Real, x| n.hypot(*x))
    }
}

impl From<DampingZone<2>> for Zone {
    fn from(z: DampingZone<2>) -> Self {
        let (p, n) = (z.face_point, z.normal);
        Self::from([p.x, p.y, n.x, n.y, z.thickness, z.beta])
    }
}

impl From<DampingZone<3>> for Zone {
    fn from(z: DampingZone<3>) -> Self {
        let (p, n) = (z.face_point, z.normal);
        Self::from([p.x, p.y, p.z, n.x, n.y, n.z, z.thickness, z.beta])
    }
}

impl Zone {
    /// Dimension of the zone's face point and normal (2 or 3).
    pub fn dim(&self) -> usize {
        (self.0.len - 2) / 2
    }
    /// Thickness `D` [m].
    pub fn thickness(&self) -> Real {
        self.0.v[self.0.len - 2]
    }
    /// Rate `β` [1/s].
    pub fn beta(&self) -> Real {
        self.0.v[self.0.len - 1]
    }
}

impl ParamType for Gravity {
    fn type_name() -> String {
        "tuple[float, float] | tuple[float, float, float]".into()
    }
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
        reals_of(name, v, [2, 3], "").map(Self)
    }
    fn to_value(&self) -> ParamValue {
        reals_value(self.as_slice())
    }
    fn check(&self, name: &str, rule: &Rule) -> Result<(), ConfigError> {
        check_finite(name, self.as_slice())?;
        if let Rule::MaxNorm(max) = *rule {
            let norm = self.norm();
            if !(norm <= max) {
                return Err(ConfigError::new(
                    name,
                    format!(
                        "got {:?} (|g| = {}); must have |g| <= {} m/s² (about 10⁴ g: beyond any \
                         free-surface flow on Earth or in a centrifuge)",
                        self.as_slice(),
                        fmt_real(norm),
                        fmt_real(max)
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl ParamType for (Real, Real) {
    fn type_name() -> String {
        "tuple[float, float]".into()
    }
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
        reals::<2>(name, v).map(|[a, b]| (a, b))
    }
    fn to_value(&self) -> ParamValue {
        reals_value(&[self.0, self.1])
    }
    fn check(&self, name: &str, rule: &Rule) -> Result<(), ConfigError> {
        let (lo, hi) = *self;
        check_finite(name, &[lo, hi])?;
        if *rule == Rule::Band && !(lo > 0.0 && lo < 1.0 && hi > 1.0) {
            return Err(ConfigError::new(
                name,
                format!("got ({lo}, {hi}); need {}", rule.allowed()),
            ));
        }
        Ok(())
    }
}

impl ParamType for Option<Domain> {
    fn type_name() -> String {
        "tuple[float, float, float, float] | tuple[float, float, float, float, float, float] | None"
            .into()
    }
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
        match v {
            ParamValue::None => Ok(None),
            _ => reals_of(name, v, [4, 6], "").map(|r| Some(Domain(r))),
        }
    }
    fn to_value(&self) -> ParamValue {
        self.map_or(ParamValue::None, |d| reals_value(d.as_slice()))
    }
    fn check(&self, name: &str, rule: &Rule) -> Result<(), ConfigError> {
        let Some(d) = self else { return Ok(()) };
        let d = d.as_slice();
        check_finite(name, d)?;
        if *rule != Rule::Box {
            return Ok(());
        }
        if d.len() == 4 && !(d[0] < d[2] && d[1] < d[3]) {
            return Err(ConfigError::new(
                name,
                format!(
                    "got {d:?}; need finite [xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax"
                ),
            ));
        }
        if d.len() == 6 && !(d[0] < d[3] && d[1] < d[4] && d[2] < d[5]) {
            return Err(ConfigError::new(
                name,
                format!(
                    "got {d:?}; need finite [xmin, ymin, zmin, xmax, ymax, zmax] with xmin < xmax, \
                     ymin < ymax, zmin < zmax"
                ),
            ));
        }
        Ok(())
    }
}

impl ParamType for bool {
    fn type_name() -> String {
        "bool".into()
    }
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
        match *v {
            ParamValue::Bool(b) => Ok(b),
            _ => Err(wrong_type(name, v, "a bool")),
        }
    }
    fn to_value(&self) -> ParamValue {
        ParamValue::Bool(*self)
    }
    fn check(&self, _name: &str, _rule: &Rule) -> Result<(), ConfigError> {
        Ok(())
    }
}

impl ParamType for u64 {
    fn type_name() -> String {
        "int".into()
    }
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
        match *v {
            ParamValue::Int(i) if i >= 0 => Ok(i as u64),
            _ => Err(wrong_type(name, v, "an int >= 0")),
        }
    }
    fn to_value(&self) -> ParamValue {
        ParamValue::Int(*self as i64)
    }
    fn check(&self, name: &str, rule: &Rule) -> Result<(), ConfigError> {
        if let Rule::Count(lo, hi) = *rule {
            if !(lo..=hi).contains(self) {
                return Err(ConfigError::new(
                    name,
                    format!("got {self}; must be >= {lo} and <= {hi}"),
                ));
            }
        }
        Ok(())
    }
}

impl ParamType for Option<usize> {
    fn type_name() -> String {
        "int | None".into()
    }
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
        match *v {
            ParamValue::None => Ok(None),
            ParamValue::Int(i) if i >= 0 => Ok(Some(i as usize)),
            ParamValue::Int(i) => Err(ConfigError::new(
                name,
                format!("got {i}; must be >= 1 or None"),
            )),
            _ => Err(wrong_type(name, v, "a positive int or None")),
        }
    }
    fn to_value(&self) -> ParamValue {
        self.map_or(ParamValue::None, |t| ParamValue::Int(t as i64))
    }
    fn check(&self, name: &str, rule: &Rule) -> Result<(), ConfigError> {
        match (self, *rule) {
            (Some(t), Rule::Count(lo, hi)) if !(lo..=hi).contains(&(*t as u64)) => {
                Err(ConfigError::new(
                    name,
                    format!("got {t}; must be >= {lo} and <= {hi}, or None for all cores"),
                ))
            }
            _ => Ok(()),
        }
    }
    fn allowed(rule: &Rule) -> String {
        format!("{}, or None (all cores)", rule.allowed())
    }
}

impl ParamType for Vec<Zone> {
    fn type_name() -> String {
        "tuple[tuple[float, float, float, float, float, float] | tuple[float, float, float, \
         float, float, float, float, float], ...]"
            .into()
    }
    fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
        let ParamValue::List(items) = v else {
            return Err(wrong_type(name, v, "a list of damping zones"));
        };
        items
            .iter()
            .enumerate()
            .map(|(k, z)| reals_of(&format!("{name}[{k}]"), z, [6, 8], "").map(Zone))
            .collect()
    }
    fn to_value(&self) -> ParamValue {
        ParamValue::List(self.iter().map(|z| reals_value(z.as_slice())).collect())
    }
    fn check(&self, name: &str, _rule: &Rule) -> Result<(), ConfigError> {
        for (k, z) in self.iter().enumerate() {
            let name = format!("{name}[{k}]");
            let (thickness, beta) = (z.thickness(), z.beta());
            if !(thickness.is_finite() && thickness > 0.0) {
                return Err(ConfigError::new(
                    name,
                    format!("thickness is {thickness}; must be > 0"),
                ));
            }
            if !(beta.is_finite() && beta >= 0.0) {
                return Err(ConfigError::new(
                    name,
                    format!("beta is {beta}; must be a finite number >= 0"),
                ));
            }
            let d = z.dim();
            let v = z.as_slice();
            let normal = v[d..2 * d].iter().fold(0.0, |n: Real, x| n.hypot(*x));
            if !v[..d].iter().all(|x| x.is_finite()) || !((normal - 1.0).abs() < 1e-9) {
                return Err(ConfigError::new(
                    name,
                    "face point must be finite and the normal a unit vector",
                ));
            }
        }
        Ok(())
    }
}

/// A role selector: an enum whose variants have fixed names (the spelling in Python, the CLI
/// and `meta.json`).
pub trait Selector: Copy + Sized + 'static {
    /// Every variant's name, in declaration order.
    const NAMES: &'static [&'static str];
    /// Every variant, in the order of [`Selector::NAMES`].
    const ALL: &'static [Self];
    /// This variant's name.
    fn name(self) -> &'static str;
    /// The variant called `s`.
    fn parse(s: &str) -> Option<Self> {
        Self::NAMES
            .iter()
            .position(|n| *n == s)
            .map(|k| Self::ALL[k])
    }
}

/// `'a', 'b' and 'c'`.
fn quoted_list(names: &[&str]) -> String {
    let q: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    match q.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => q.join(""),
    }
}

/// Declares a role-selector enum (or, with `impl`, makes an existing enum one): the variants
/// with their names, [`Selector`], `Display` and [`ParamType`].
macro_rules! selector {
    ($(#[$meta:meta])* pub enum $name:ident {
        $($(#[doc = $doc:literal])* $var:ident = $text:literal),+ $(,)?
    }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[doc = $doc])* $var),+
        }
        selector!(impl $name { $($var = $text),+ });
    };
    (impl $name:ident { $($var:ident = $text:literal),+ }) => {
        impl Selector for $name {
            const NAMES: &'static [&'static str] = &[$($text),+];
            const ALL: &'static [Self] = &[$($name::$var),+];
            fn name(self) -> &'static str {
                match self {
                    $($name::$var => $text),+
                }
            }
        }
        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
        impl ParamType for $name {
            fn type_name() -> String {
                "str".into()
            }
            fn from_value(name: &str, v: &ParamValue) -> Result<Self, ConfigError> {
                match v {
                    ParamValue::Str(s) => Self::parse(s),
                    _ => None,
                }
                .ok_or_else(|| {
                    ConfigError::new(
                        name,
                        format!(
                            "got {}; allowed values are {}",
                            v.repr(),
                            quoted_list(Self::NAMES)
                        ),
                    )
                })
            }
            fn to_value(&self) -> ParamValue {
                ParamValue::Str(self.name().into())
            }
            fn check(&self, _name: &str, _rule: &Rule) -> Result<(), ConfigError> {
                Ok(())
            }
            fn allowed(_rule: &Rule) -> String {
                quoted_list(Self::NAMES)
            }
            fn choices() -> &'static [&'static str] {
                Self::NAMES
            }
        }
    };
}

selector!(impl WallSlip { FreeSlip = "free", NoSlip = "no-slip" });

selector! {
    /// Smoothing kernel (`kernel`).
    pub enum KernelKind {
        /// Wendland C2 (Wendland 1995; Dehnen & Aly 2012), support `2h`.
        WendlandC2 = "wendland_c2",
        /// Wendland C4 (Wendland 1995; Dehnen & Aly 2012), support `2h`.
        WendlandC4 = "wendland_c4",
    }
}

selector! {
    /// Density-diffusion term of the continuity equation (`density_diffusion`).
    pub enum DensityDiffusion {
        /// Antuono et al. (2010), with the renormalised density gradient.
        Antuono = "antuono",
        /// Molteni & Colagrossi (2009), without gradient correction.
        MolteniColagrossi = "molteni_colagrossi",
        /// No density diffusion.
        None = "none",
    }
}

selector! {
    /// Viscous term of the momentum equation (`viscosity`).
    pub enum Viscosity {
        /// Monaghan (1992) artificial viscosity with coefficient `alpha`.
        Artificial = "artificial",
        /// Laminar viscosity (Morris, Fox & Zhu 1997) with dynamic viscosity `mu`.
        Laminar = "laminar",
    }
}

selector! {
    /// Solid-wall model (`wall_model`).
    pub enum WallModel {
        /// Adami, Hu & Adams (2012) dummy particles with extrapolated pressure.
        Adami = "adami",
    }
}

selector! {
    /// Time integrator (`integrator`).
    pub enum Integrator {
        /// Second-order predictor–corrector (docs/method.md §7).
        PredictorCorrector = "predictor_corrector",
        /// Classical fourth-order Runge–Kutta, four evaluations per step (docs/method.md §7).
        Rk4 = "rk4",
    }
}

selector! {
    /// Particle shifting (`shifting`, docs/method.md §12).
    pub enum Shifting {
        /// No shifting: particles move with the flow.
        None = "none",
        /// Sun, Colagrossi, Marrone & Zhang (2017), δ⁺-SPH, with the free-surface treatment
        /// of docs/method.md §12 ([`crate::shifting`]).
        Sun2017 = "sun2017",
    }
}

selector! {
    /// How the pair terms evaluate `a · b + c` (`multiply_add`; [`crate::simd::MulAdd`]).
    pub enum MultiplyAdd {
        /// Product and sum rounded separately (two roundings): the arithmetic of every result
        /// before this choice existed.
        Separate = "separate",
        /// Fused multiply–add, one rounding (IEEE 754 fusedMultiplyAdd; hardware FMA where
        /// the CPU has it, the C library's exact `fma` otherwise).
        Fused = "fused",
    }
}

/// Whether a parameter changes results or only speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// Part of the model: changes results.
    Physics,
    /// Speed only: results are bitwise identical for any value.
    Speed,
}

impl Group {
    /// `"physics"` or `"speed"`.
    pub fn name(self) -> &'static str {
        match self {
            Group::Physics => "physics",
            Group::Speed => "speed",
        }
    }
}

/// One row of the parameter schema.
#[derive(Debug, Clone)]
pub struct ParamInfo {
    /// Name (the keyword in Python, the key in `meta.json` and `--set`).
    pub name: &'static str,
    /// Type, in Python spelling.
    pub type_name: String,
    /// Default value.
    pub default: ParamValue,
    /// Unit (empty: dimensionless or not a quantity).
    pub unit: &'static str,
    /// Allowed values, in words.
    pub allowed: String,
    /// The names a selector takes (empty for other parameters).
    pub choices: &'static [&'static str],
    /// Whether the parameter changes results or only speed.
    pub group: Group,
    /// Doc text.
    pub doc: String,
}

/// Declares the solver parameters: see the module doc.
macro_rules! params {
    ($(
        $(#[doc = $doc:literal])*
        $name:ident: $ty:ty = $default:expr, unit $unit:literal, $group:ident, $rule:expr;
    )+) => {
        /// Solver parameters (declared once, in `rust/params.rs`). Defaults are those of
        /// `rsph.Simulation` and `rsph.SolverParams`.
        #[derive(Debug, Clone, PartialEq)]
        pub struct Params {
            $($(#[doc = $doc])* pub $name: $ty,)+
        }

        impl Default for Params {
            fn default() -> Self {
                Self { $($name: $default,)+ }
            }
        }

        impl Params {
            /// Every parameter's name, in declaration (and validation) order.
            pub const NAMES: &'static [&'static str] = &[$(stringify!($name)),+];

            /// Checks every parameter against its [`Rule`], in declaration order; the error
            /// names the parameter, the value and what is allowed.
            pub fn validate(&self) -> Result<(), ConfigError> {
                $(ParamType::check(&self.$name, stringify!($name), &$rule)?;)+
                self.check_combined()
            }

            /// Sets parameter `name` from `value` (type-checked; the rules are checked by
            /// [`Params::validate`]).
            pub fn set(&mut self, name: &str, value: &ParamValue) -> Result<(), ConfigError> {
                match name {
                    $(stringify!($name) => {
                        self.$name = <$ty as ParamType>::from_value(name, value)?;
                    })+
                    _ => return Err(unknown(name)),
                }
                Ok(())
            }

            /// The value of parameter `name`.
            pub fn get(&self, name: &str) -> Option<ParamValue> {
                match name {
                    $(stringify!($name) => Some(ParamType::to_value(&self.$name)),)+
                    _ => None,
                }
            }

            /// The schema: one row per parameter, in declaration order.
            pub fn schema() -> Vec<ParamInfo> {
                let d = Self::default();
                vec![$(ParamInfo {
                    name: stringify!($name),
                    type_name: <$ty as ParamType>::type_name(),
                    default: ParamType::to_value(&d.$name),
                    unit: $unit,
                    allowed: <$ty as ParamType>::allowed(&$rule),
                    choices: <$ty as ParamType>::choices(),
                    group: Group::$group,
                    doc: doc_text(&[$($doc),*]),
                }),+]
            }
        }
    };
}

fn unknown(name: &str) -> ConfigError {
    ConfigError::new(
        name,
        format!(
            "unknown solver parameter; known: {}",
            Params::NAMES.join(", ")
        ),
    )
}

/// Doc-comment lines joined into one paragraph.
fn doc_text(lines: &[&str]) -> String {
    lines
        .iter()
        .map(|l| l.trim())
        .collect::<Vec<_>>()
        .join(" ")
        .trim()
        .to_string()
}

params! {
    /// Lattice spacing; particle mass `m_i = ρ_i(0) dx²`.
    dx: Real = 0.01, unit "m", Physics, Rule::Positive;
    /// Artificial speed of sound.
    c0: Real = 31.3, unit "m/s", Physics, Rule::Positive;
    /// Reference density.
    rho0: Real = 1000.0, unit "kg/m³", Physics, Rule::Positive;
    /// Smoothing length over lattice spacing, `h / dx`.
    h_factor: Real = 2.0, unit "", Physics, Rule::Closed(H_FACTOR_RANGE.0, H_FACTOR_RANGE.1);
    /// Gravity vector: 2 numbers in 2D, 3 in 3D (y up); the default (0, -9.81) is (0, -9.81, 0)
    /// in 3D.
    gravity: Gravity = Gravity::from(DEFAULT_GRAVITY), unit "m/s²", Physics, Rule::MaxNorm(MAX_GRAVITY);
    /// δ-term (density diffusion) coefficient.
    delta: Real = 0.1, unit "", Physics, Rule::Closed(0.0, 1.0);
    /// Artificial viscosity coefficient α (used by `viscosity = "artificial"`).
    alpha: Real = 0.02, unit "", Physics, Rule::Closed(0.0, 10.0);
    /// Acoustic CFL number, `Δt ≤ cfl h / c0` (docs/method.md §7). None: the integrator's
    /// own ([`Integrator::cfl`]: 0.25 for the predictor–corrector, 1.0 for RK4).
    cfl: Option<Real> = None, unit "", Physics, Rule::LeftOpen(0.0, 1.0);
    /// Force (acceleration) CFL number, `Δt ≤ cfl_force √(h / |a|)`. None: the integrator's
    /// own, as `cfl`.
    cfl_force: Option<Real> = None, unit "", Physics, Rule::LeftOpen(0.0, 1.0);
    /// Wall slip condition (free: walls take no part in the viscous term; no-slip: Adami's
    /// mirrored wall velocity).
    wall_slip: WallSlip = WallSlip::FreeSlip, unit "", Physics, Rule::Any;
    /// Clamp the Adami wall pressure at `p_w ≥ 0`.
    clamp_wall_pressure: bool = true, unit "", Physics, Rule::Any;
    /// Damping zones `(x, y, nx, ny, thickness, beta)`: a point on the wall face, the unit
    /// normal into the fluid, the thickness [m] and the rate β [1/s] (docs/method.md §3); in 3D
    /// `(x, y, z, nx, ny, nz, thickness, beta)` (the face is a plane).
    damping: Vec<Zone> = Vec::new(), unit "", Physics, Rule::Zones;
    /// Allowed `ρ/ρ0` band; outside it the run stops as diverged.
    density_band: (Real, Real) = (0.75, 1.25), unit "", Physics, Rule::Band;
    /// Domain `[xmin, ymin, xmax, ymax]` (3D: `[xmin, ymin, zmin, xmax, ymax, zmax]`); a fluid
    /// particle leaving it through a face that is not in `open_faces` stops the run. None: the initial bounding box plus 2h at sides and
    /// bottom and the box height (≥ 1 m) on top when there are walls, plus its largest extent on
    /// every side when there are none.
    domain: Option<Domain> = None, unit "m", Physics, Rule::Box;
    /// Open faces of the domain: a fluid particle past one is removed and counted in the
    /// outflow ledger (docs/method.md §14; `left`/`right`: x = xmin/xmax, `bottom`/`top`:
    /// y = ymin/ymax, `back`/`front`: z = zmin/zmax, 3D only); every other face is closed.
    open_faces: OpenFaces = OpenFaces::NONE, unit "", Physics, Rule::Any;
    /// Periodic along x: the domain's width `xmax − xmin` is the period, fluid leaving one
    /// side re-enters at the other and interacts across it (needs `domain`; no wall particle
    /// within 2h of the sides x = xmin, xmax; docs/method.md §10).
    periodic_x: bool = false, unit "", Physics, Rule::Any;
    /// Periodic along y, as `periodic_x` with the height `ymax − ymin` as the period.
    periodic_y: bool = false, unit "", Physics, Rule::Any;
    /// Periodic along z (3D only; refused in 2D), as `periodic_x` with the depth `zmax − zmin`
    /// as the period.
    periodic_z: bool = false, unit "", Physics, Rule::Any;
    /// Symmetry (mirror) plane x = symmetry_x [m] (None: none): only the side of the plane
    /// where the fluid is is simulated; fluid and walls within the support of the plane get
    /// mirror images (normal velocity reversed), and a particle crossing it is reflected back
    /// (docs/method.md §15). Needs gravity parallel to the plane; no particle on the other side
    /// or within dx/4 of the plane; not with periodic_x.
    symmetry_x: Option<Real> = None, unit "m", Physics, Rule::Any;
    /// Symmetry plane y = symmetry_y [m], as `symmetry_x` (gravity must have no y component).
    symmetry_y: Option<Real> = None, unit "m", Physics, Rule::Any;
    /// Symmetry plane z = symmetry_z [m] (3D only; refused in 2D), as `symmetry_x`.
    symmetry_z: Option<Real> = None, unit "m", Physics, Rule::Any;
    /// Smoothing kernel.
    kernel: KernelKind = KernelKind::WendlandC2, unit "", Physics, Rule::Any;
    /// Density-diffusion term.
    density_diffusion: DensityDiffusion = DensityDiffusion::Antuono, unit "", Physics, Rule::Any;
    /// Viscous term.
    viscosity: Viscosity = Viscosity::Artificial, unit "", Physics, Rule::Any;
    /// Dynamic viscosity μ (used by `viscosity = "laminar"`; water at 20 °C).
    mu: Real = 1e-3, unit "Pa·s", Physics, Rule::Positive;
    /// Solid-wall model.
    wall_model: WallModel = WallModel::Adami, unit "", Physics, Rule::Any;
    /// Time integrator.
    integrator: Integrator = Integrator::Rk4, unit "", Physics, Rule::Any;
    /// Particle shifting after each step (docs/method.md §12).
    shifting: Shifting = Shifting::None, unit "", Physics, Rule::Any;
    /// Coefficient `R` of the anti-clustering term `1 + R (W_ij / W(dx))⁴` of the shift
    /// (Sun et al. 2017: 0.2; used by `shifting = "sun2017"`).
    shifting_r: Real = 0.2, unit "", Physics, Rule::Closed(0.0, 1.0);
    /// Largest shift per step as a fraction of `|u|_max Δt`, the distance the fastest particle
    /// is carried in the step (Sun et al. 2019: `|δu| ≤ |u|_max / 2`; used by
    /// `shifting = "sun2017"`).
    shifting_max: Real = 0.5, unit "", Physics, Rule::LeftOpen(0.0, 1.0);
    /// Correct density and velocity to first order for the shift, `ρ += ∇ρ·δr`,
    /// `u += (∇u) δr` (renormalised gradients; Sun et al. 2017 leave them uncorrected).
    shifting_correction: bool = false, unit "", Physics, Rule::Any;
    /// Arithmetic of the neighbour loops' pair terms (kernel, continuity, δ-term, viscosity):
    /// "separate" rounds every product and sum; "fused" evaluates each `a·b + c` as one fused
    /// multiply–add (one rounding: fewer instructions on CPUs with FMA). A physics parameter
    /// because it changes results at round-off (every neighbour loop — scalar, AVX2,
    /// AVX-512 — gives the same bits within one choice, on any CPU); docs/performance.md
    /// "AVX-512 and FMA".
    multiply_add: MultiplyAdd = MultiplyAdd::Separate, unit "", Physics, Rule::Any;
    /// Verlet skin of the neighbour lists as a fraction of the support `2h` (0: rebuild the
    /// lists at every evaluation). Speed only: results are bitwise identical for any value.
    neighbor_skin: Real = 0.1, unit "", Speed, Rule::Closed(0.0, 1.0);
    /// Reorder fluid storage by cell every this many steps (0: never). Speed only: results
    /// are bitwise identical for any value.
    reorder_every: u64 = 100, unit "", Speed, Rule::Any;
    /// Worker threads (None: all cores). Speed only: results are bitwise identical for any
    /// value.
    threads: Option<usize> = None, unit "", Speed, Rule::Count(1, MAX_THREADS);
}

impl Integrator {
    /// Right-hand-side evaluations per step.
    pub fn evaluations(self) -> usize {
        match self {
            Integrator::PredictorCorrector => 2,
            Integrator::Rk4 => 4,
        }
    }

    /// The CFL number `cfl` and `cfl_force` take when not given: the largest of the time-step
    /// study (docs/performance.md, "Time step and integrator") at which every paper metric
    /// of `single`, `vertical` and a horizontal-sweep case stays within 2 % of the
    /// predictor–corrector at 0.25 — the paper's choice, kept for the predictor–corrector.
    pub fn cfl(self) -> Real {
        match self {
            Integrator::PredictorCorrector => 0.25,
            Integrator::Rk4 => 1.0,
        }
    }
}

impl Params {
    /// The acoustic CFL number in use: `cfl`, or the integrator's own ([`Integrator::cfl`]).
    pub fn acoustic_cfl(&self) -> Real {
        self.cfl.unwrap_or(self.integrator.cfl())
    }

    /// The force CFL number in use: `cfl_force`, or the integrator's own.
    pub fn force_cfl(&self) -> Real {
        self.cfl_force.unwrap_or(self.integrator.cfl())
    }

    /// Rules that involve several parameters (run after every row's own rule).
    fn check_combined(&self) -> Result<(), ConfigError> {
        let periodic = [self.periodic_x, self.periodic_y, self.periodic_z];
        for (a, axis) in ["x", "y", "z"].iter().enumerate() {
            if periodic[a]
                && (self.open_faces.is_open(a, false) || self.open_faces.is_open(a, true))
            {
                return Err(ConfigError::new(
                    "open_faces",
                    format!(
                        "got {}, but periodic_{axis} is True: a face of a periodic axis cannot \
                         be open; open another face or set periodic_{axis} = False",
                        ParamType::to_value(&self.open_faces).repr()
                    ),
                ));
            }
        }
        let acoustic = self.acoustic_cfl() * self.h() / self.c0;
        for (k, z) in self.damping.iter().enumerate() {
            if z.beta() * acoustic > MAX_DAMPING_STEP {
                return Err(ConfigError::new(
                    format!("damping[{k}]"),
                    format!(
                        "beta is {} 1/s; must be <= {} / (cfl h / c0) = {} 1/s (the damping \
                         relaxation must be resolved by the acoustic step cfl h / c0 = {:.3e} s; \
                         a larger beta only makes the steps smaller)",
                        fmt_real(z.beta()),
                        fmt_real(MAX_DAMPING_STEP),
                        fmt_real(MAX_DAMPING_STEP / acoustic),
                        acoustic
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Smoothing length `h = h_factor · dx`.
    pub fn h(&self) -> Real {
        self.h_factor * self.dx
    }

    /// Gravity as a vector of dimension `N`: `gravity` must have `N` numbers, except that the
    /// 2D default `(0, −9.81)` stands for `(0, −9.81, 0)` in 3D (the default follows the
    /// dimension; y is up in both).
    pub fn gravity_of<const N: usize>(&self) -> Result<VectorOf<N>, ConfigError>
    where
        Dims<N>: Dim,
    {
        let g = self.gravity.as_slice();
        if g.len() == N {
            return Ok(self.gravity.0.vector::<N>(0));
        }
        if N == 3 && g == DEFAULT_GRAVITY {
            return Ok(VectorOf::<N>::from_fn(|a| if a == 1 { g[1] } else { 0.0 }));
        }
        Err(ConfigError::new(
            "gravity",
            format!(
                "got {g:?} ({} numbers), but the particles are {N}D ((N, {N}) arrays); give {N} \
                 numbers {}",
                g.len(),
                if N == 3 { "(gx, gy, gz)" } else { "(gx, gy)" }
            ),
        ))
    }

    /// The domain box in dimension `N` (None when not given), or the refusal of a box of the
    /// other dimension.
    pub fn domain_of<const N: usize>(&self) -> Result<Option<Bounds<Dims<N>>>, ConfigError>
    where
        Dims<N>: Dim,
    {
        let Some(d) = self.domain else {
            return Ok(None);
        };
        Bounds::from_slice(d.as_slice()).map(Some).ok_or_else(|| {
            ConfigError::new(
                "domain",
                format!(
                    "got {:?} ({} numbers), but the particles are {N}D ((N, {N}) arrays); give {}",
                    d.as_slice(),
                    d.as_slice().len(),
                    if N == 3 {
                        "[xmin, ymin, zmin, xmax, ymax, zmax]"
                    } else {
                        "[xmin, ymin, xmax, ymax]"
                    }
                ),
            )
        })
    }

    /// The damping zones in dimension `N`, or the refusal of a zone of the other dimension.
    pub fn damping_of<const N: usize>(&self) -> Result<Vec<DampingZone<N>>, ConfigError>
    where
        Dims<N>: Dim,
    {
        self.damping
            .iter()
            .enumerate()
            .map(|(k, z)| {
                if z.dim() != N {
                    return Err(ConfigError::new(
                        format!("damping[{k}]"),
                        format!(
                            "has {} numbers (a {}D zone), but the particles are {N}D ((N, {N}) \
                             arrays); give {}",
                            z.as_slice().len(),
                            z.dim(),
                            if N == 3 {
                                "(x, y, z, nx, ny, nz, thickness, beta)"
                            } else {
                                "(x, y, nx, ny, thickness, beta)"
                            }
                        ),
                    ));
                }
                Ok(DampingZone {
                    face_point: z.0.vector::<N>(0),
                    normal: z.0.vector::<N>(N),
                    thickness: z.thickness(),
                    beta: z.beta(),
                })
            })
            .collect()
    }

    /// The periodic axes in dimension `N` (`periodic_z` only in 3D: refused by name in 2D).
    pub fn periodic_axes<const N: usize>(&self) -> Result<[bool; N], ConfigError> {
        if N == 2 && self.periodic_z {
            return Err(ConfigError::new(
                "periodic_z",
                "got True, but the particles are 2D ((N, 2) arrays); periodic_z exists only in 3D",
            ));
        }
        let all = [self.periodic_x, self.periodic_y, self.periodic_z];
        Ok(std::array::from_fn(|a| all[a]))
    }

    /// The open faces in dimension `N` (`back`/`front` only in 3D: refused by name in 2D).
    pub fn open_faces_of<const N: usize>(&self) -> Result<OpenFaces, ConfigError> {
        if self.open_faces.axes_used() > N {
            return Err(ConfigError::new(
                "open_faces",
                format!(
                    "got {}, but the particles are {N}D ((N, {N}) arrays); 'back' and 'front' \
                     (z = zmin, zmax) exist only in 3D",
                    ParamType::to_value(&self.open_faces).repr()
                ),
            ));
        }
        Ok(self.open_faces)
    }

    /// The symmetry plane coordinates in dimension `N` (`symmetry_z` only in 3D: refused by
    /// name in 2D).
    pub fn symmetry_planes<const N: usize>(&self) -> Result<[Option<Real>; N], ConfigError> {
        if let (2, Some(z)) = (N, self.symmetry_z) {
            return Err(ConfigError::new(
                "symmetry_z",
                format!(
                    "got {}, but the particles are 2D ((N, 2) arrays); symmetry_z exists only in 3D",
                    fmt_real(z)
                ),
            ));
        }
        let all = [self.symmetry_x, self.symmetry_y, self.symmetry_z];
        Ok(std::array::from_fn(|a| all[a]))
    }

    /// Every dimension-sized parameter checked against dimension `N` (before any work).
    pub fn check_dimension<const N: usize>(&self) -> Result<(), ConfigError>
    where
        Dims<N>: Dim,
    {
        self.gravity_of::<N>()?;
        self.domain_of::<N>()?;
        self.damping_of::<N>()?;
        self.periodic_axes::<N>()?;
        self.open_faces_of::<N>()?;
        self.symmetry_planes::<N>()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_every_rule_fits_its_type() {
        Params::default().validate().unwrap();
        let schema = Params::schema();
        assert_eq!(schema.len(), Params::NAMES.len());
        for row in &schema {
            assert!(!row.doc.is_empty(), "{} has no doc", row.name);
            // every default round-trips through its value form
            let mut p = Params::default();
            p.set(row.name, &row.default).unwrap();
            assert_eq!(p, Params::default(), "{}", row.name);
        }
    }

    fn refusal(name: &str, v: ParamValue) -> String {
        let mut p = Params::default();
        match p.set(name, &v) {
            Err(e) => e.to_string(),
            Ok(()) => p.validate().unwrap_err().to_string(),
        }
    }

    #[test]
    fn refusals_name_the_parameter_the_value_and_what_is_allowed() {
        use ParamValue::*;
        let cases = [
            ("dx", Float(0.0), "dx: got 0; must be a finite number > 0"),
            ("dx", Float(Real::NAN), "dx: got nan; must be finite"),
            (
                "dx",
                Str("0.01".into()),
                "dx: got '0.01'; must be a real number",
            ),
            (
                "h_factor",
                Int(5),
                "h_factor: got 5; allowed range is [1, 4]",
            ),
            ("cfl", Float(1.5), "cfl: got 1.5; allowed range is (0, 1]"),
            (
                "gravity",
                List(vec![Float(0.0)]),
                "gravity: got 1 values; must be 2 numbers",
            ),
            (
                "gravity",
                List(vec![Float(0.0), Float(Real::INFINITY)]),
                "gravity[1]: got inf; must be finite",
            ),
            (
                "wall_slip",
                Str("noslip".into()),
                "wall_slip: got 'noslip'; allowed values are 'free' and 'no-slip'",
            ),
            (
                "kernel",
                Str("cubic".into()),
                "kernel: got 'cubic'; allowed values are 'wendland_c2' and 'wendland_c4'",
            ),
            (
                "density_diffusion",
                Int(1),
                "density_diffusion: got 1; allowed values are 'antuono', \
                 'molteni_colagrossi' and 'none'",
            ),
            (
                "threads",
                Int(0),
                "threads: got 0; must be >= 1 and <= 1024",
            ),
            (
                "threads",
                Float(1.5),
                "threads: got 1.5; must be a positive int or None",
            ),
            (
                "reorder_every",
                Int(-1),
                "reorder_every: got -1; must be an int >= 0",
            ),
            (
                "clamp_wall_pressure",
                Int(1),
                "clamp_wall_pressure: got 1; must be a bool",
            ),
            (
                "density_band",
                List(vec![Float(1.1), Float(1.2)]),
                "density_band: got (1.1, 1.2); need 0 < lo < 1 < hi",
            ),
            (
                "domain",
                List(vec![Float(0.0), Float(0.0), Float(-1.0), Float(1.0)]),
                "domain: got [0.0, 0.0, -1.0, 1.0]",
            ),
            (
                "mu",
                Float(-1e-3),
                "mu: got -0.001; must be a finite number > 0",
            ),
            (
                "foo",
                Int(1),
                "foo: unknown solver parameter; known: dx, c0,",
            ),
        ];
        for (name, v, want) in cases {
            let got = refusal(name, v);
            assert!(
                got.starts_with(want),
                "{name}: {got:?} does not start with {want:?}"
            );
        }
    }

    #[test]
    fn selectors_parse_their_names() {
        for &k in KernelKind::ALL {
            assert_eq!(KernelKind::parse(k.name()), Some(k));
            assert_eq!(k.to_string(), k.name());
        }
        assert_eq!(
            DensityDiffusion::parse("none"),
            Some(DensityDiffusion::None)
        );
    }
}
