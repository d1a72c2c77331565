//! The controller registry: every law declares its parameters once, and
//! everything else is derived from that declaration.
//!
//! A law is a [`Controller`] that also implements [`Law`]: a name, a gains
//! type and a constructor. Its gains type is declared with [`gains!`](crate::gains),
//! one line per parameter giving its name (the field), type (hence shape),
//! unit, validation [`Rule`] and the tuner's [`Search`] range:
//!
//! ```text
//! qtra_core::gains! {
//!     /// Gains of `Pd`.
//!     pub struct PdGains for Pd {
//!         /// Proportional gain.
//!         kp: Vec3, "1/s²", NonNegative, log(1.0, 1e4);
//!     }
//! }
//! ```
//!
//! From that table ([`Gains::PARAMS`]) come validation ([`ParamSet::validate`]),
//! get/set by key ([`ParamSet::get`], [`ParamSet::set`]), the key list of error
//! messages ([`KeyList`]), the Python `gains` dict in both directions (shapes
//! from [`Param::shape`]), the tuner's gain space (from [`Param::search`]) and
//! the shipped-gains file (keys and lengths). Defaults are the gains type's
//! `Default`, written by hand because each carries its reasoning.
//!
//! The built-in laws are listed once, in [`controllers!`](crate::controllers)
//! in `controller/mod.rs`, which derives [`ControllerKind`](super::ControllerKind),
//! [`AnyGains`](super::AnyGains) and [`AnyController`](super::AnyController)
//! (run-time choice by name, dispatch by `match`, no heap). A law outside the
//! core (`examples/laws/pd_feedforward.rs`) needs no registration at all to fly:
//! `Simulation`, the metrics, the MCAP writer, the tuner and the control-loop
//! bench are generic over [`Law`]. See `docs/ADDING_A_CONTROLLER.md`.

use core::fmt;

use super::Controller;
use crate::error::{finite_all, non_negative_all, positive_all, Error};
use crate::params::Inertia;
use crate::rbf::INPUTS;
use crate::Vec3;

/// The rule every value of a parameter must meet (cross-parameter rules are
/// the gains type's [`ParamSet::check`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Finite.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// In [0, 1].
    UnitInterval,
}

impl Rule {
    /// `Ok(())` if every value of `v` meets the rule; else the error names
    /// `arg` and the first value that breaks it.
    pub fn check(self, arg: &'static str, v: &[f64]) -> Result<(), Error> {
        match self {
            Rule::Finite => finite_all(arg, v),
            Rule::Positive => positive_all(arg, v),
            Rule::NonNegative => non_negative_all(arg, v),
            Rule::UnitInterval => {
                non_negative_all(arg, v)?;
                match v.iter().position(|&x| x > 1.0) {
                    Some(i) => Err(Error::invalid_at(arg, i, "<= 1", v[i])),
                    None => Ok(()),
                }
            }
        }
    }

    /// The rule in words, as the error messages phrase it.
    pub const fn phrase(self) -> &'static str {
        match self {
            Rule::Finite => "finite",
            Rule::Positive => "finite and > 0",
            Rule::NonNegative => "finite and >= 0",
            Rule::UnitInterval => "in [0, 1]",
        }
    }
}

/// How a tuner's coordinate maps to a gain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// gain = coordinate.
    Linear,
    /// gain = 10^coordinate (positive gains spanning decades).
    Log,
}

/// Where the tuner searches a parameter: value i in `ranges[i % ranges.len()]`
/// (gain units), so the RBF centres, stored as `[s, ṡ]` pairs, alternate an s
/// range and an ṡ range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Search {
    /// (lowest, highest), cycled over the parameter's values.
    pub ranges: &'static [(f64, f64)],
    /// Search scale.
    pub scale: Scale,
}

/// One declared parameter of a law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// Its key: the field name, the Python `gains` key, the MCAP metadata key.
    pub name: &'static str,
    /// Array shape (per-channel vectors `[3]`, the RBF widths `[3, H]`,
    /// centres `[3, H, 2]`), values stored flat, row-major.
    pub shape: &'static [usize],
    /// SI unit of the values.
    pub unit: &'static str,
    /// Validation of each value.
    pub rule: Rule,
    /// The tuner's search range; `None`: not tuned (keeps its default).
    pub search: Option<Search>,
    /// What it is, with the equation it comes from.
    pub doc: &'static str,
}

impl Param {
    /// Number of values.
    pub const fn len(&self) -> usize {
        let mut n = 1;
        let mut i = 0;
        while i < self.shape.len() {
            n *= self.shape[i];
            i += 1;
        }
        n
    }

    /// A parameter has at least one value (shapes have no zero dimension).
    pub const fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The keys of a parameter table, displayed comma-separated (error messages).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyList(pub &'static [Param]);

impl fmt::Display for KeyList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(p.name)?;
        }
        Ok(())
    }
}

/// A field type a parameter can have, stored as flat `f64`s.
pub trait Field {
    /// Its array shape.
    const SHAPE: &'static [usize];
    /// The values, row-major.
    fn flat(&self) -> &[f64];
    /// The values, writable.
    fn flat_mut(&mut self) -> &mut [f64];
}

impl Field for f64 {
    const SHAPE: &'static [usize] = &[];
    fn flat(&self) -> &[f64] {
        core::slice::from_ref(self)
    }
    fn flat_mut(&mut self) -> &mut [f64] {
        core::slice::from_mut(self)
    }
}

impl Field for Vec3 {
    const SHAPE: &'static [usize] = &[3];
    fn flat(&self) -> &[f64] {
        self.as_slice()
    }
    fn flat_mut(&mut self) -> &mut [f64] {
        self.as_mut_slice()
    }
}

impl<const N: usize> Field for [f64; N] {
    const SHAPE: &'static [usize] = &[N];
    fn flat(&self) -> &[f64] {
        self
    }
    fn flat_mut(&mut self) -> &mut [f64] {
        self
    }
}

impl<const H: usize> Field for [[f64; H]; 3] {
    const SHAPE: &'static [usize] = &[3, H];
    fn flat(&self) -> &[f64] {
        self.as_flattened()
    }
    fn flat_mut(&mut self) -> &mut [f64] {
        self.as_flattened_mut()
    }
}

impl<const H: usize> Field for [[[f64; INPUTS]; H]; 3] {
    const SHAPE: &'static [usize] = &[3, H, INPUTS];
    fn flat(&self) -> &[f64] {
        self.as_flattened().as_flattened()
    }
    fn flat_mut(&mut self) -> &mut [f64] {
        self.as_flattened_mut().as_flattened_mut()
    }
}

/// Parameters addressable by key: what the binding, the tuner, the logs and
/// the shipped-gains file see of any gains, known at compile time or not.
pub trait ParamSet {
    /// The parameter table.
    fn params(&self) -> &'static [Param];
    /// The values of parameter `i` of [`ParamSet::params`].
    fn values(&self, i: usize) -> &[f64];
    /// The values of parameter `i`, writable.
    fn values_mut(&mut self, i: usize) -> &mut [f64];
    /// Rules between parameters, after every parameter met its own.
    fn check(&self) -> Result<(), Error> {
        Ok(())
    }

    /// The conditions of the law's own stability analysis at these gains,
    /// under `assumptions` (`docs/MODEL.md` §5), each handed to `each`. A law
    /// declares them beside its table (`conditions = …;` in
    /// [`gains!`](crate::gains)); the default is none.
    fn conditions(&self, assumptions: &super::Assumptions, each: &mut dyn FnMut(super::Condition)) {
        let _ = (assumptions, each);
    }

    /// Whether every condition of [`ParamSet::conditions`] holds, and the sum
    /// of their [`Condition::violation`](super::Condition::violation)s.
    fn conformance(&self, assumptions: &super::Assumptions) -> (bool, f64) {
        let (mut all, mut total) = (true, 0.0);
        self.conditions(assumptions, &mut |c| {
            all &= c.holds();
            total += c.violation();
        });
        (all, total)
    }

    /// The keys, for error messages.
    fn key_list(&self) -> KeyList {
        KeyList(self.params())
    }

    /// The values of `key`, or `None` for a key these gains lack.
    fn get(&self, key: &str) -> Option<&[f64]> {
        let i = self.params().iter().position(|p| p.name == key)?;
        Some(self.values(i))
    }

    /// Overwrites `key` with `values` (checked for length, not for range:
    /// [`ParamSet::validate`] does that).
    fn set(&mut self, key: &str, values: &[f64]) -> Result<(), Error> {
        let params = self.params();
        let Some(i) = params.iter().position(|p| p.name == key) else {
            return Err(Error::UnknownKey { arg: "gains key", keys: KeyList(params) });
        };
        let slot = self.values_mut(i);
        if values.len() != slot.len() {
            return Err(Error::Shape { arg: params[i].name, expected: slot.len(), got: values.len() });
        }
        slot.copy_from_slice(values);
        Ok(())
    }

    /// Every parameter's rule, in table order, then [`ParamSet::check`].
    fn validate(&self) -> Result<(), Error> {
        for (i, p) in self.params().iter().enumerate() {
            p.rule.check(p.name, self.values(i))?;
        }
        self.check()
    }
}

/// The gains type of one law: a `Copy` struct whose table is a constant.
/// Declare it with [`gains!`](crate::gains).
pub trait Gains: ParamSet + Copy + Default + PartialEq + fmt::Debug + Send + Sync + 'static {
    /// The parameter table, in declaration order.
    const PARAMS: &'static [Param];
    /// The law these gains are for.
    type Law: Law<Gains = Self>;
}

/// Gains that build their controller: one law's [`Gains`] or the run-time
/// choice [`AnyGains`](super::AnyGains). What the tuner's cost, the batch
/// engine and the logs are generic over.
pub trait GainSet: ParamSet + Copy + PartialEq + fmt::Debug + Send + Sync + 'static {
    /// The controller they build.
    type Controller: Controller + Clone + Send;
    /// The controller with these gains on the nominal model of `inertia`.
    fn build(&self, inertia: &Inertia) -> Result<Self::Controller, Error>;
    /// The law's name.
    fn law(&self) -> &'static str;
}

impl<G: Gains> GainSet for G {
    type Controller = G::Law;
    fn build(&self, inertia: &Inertia) -> Result<G::Law, Error> {
        G::Law::new(*self, inertia)
    }
    fn law(&self) -> &'static str {
        G::Law::NAME
    }
}

/// A control law the registry knows: a [`Controller`] with a name, a gains
/// type and a constructor on the nominal model of an inertia.
pub trait Law: Controller + Clone + Send + Sync + 'static {
    /// The name in the Python API, the reports and the logs (`"smc_sat"`).
    const NAME: &'static str;
    /// Its parameters.
    type Gains: Gains<Law = Self>;
    /// The controller with `gains` (validated) on the nominal model of
    /// `inertia`.
    fn new(gains: Self::Gains, inertia: &Inertia) -> Result<Self, Error>;
    /// The gains it was built with.
    fn gains(&self) -> &Self::Gains;
}

/// Declares a law's gains struct and its parameter table at once.
///
/// ```
/// use qtra_core::controller::{Controller, Gains, Law, ParamSet, Status};
/// use qtra_core::model::{angles, rates};
/// use qtra_core::params::Inertia;
/// use qtra_core::scenario::RefSample;
/// use qtra_core::{Error, Mat3, State, Vec3};
///
/// qtra_core::gains! {
///     /// Gains of a PD law.
///     pub struct PdGains for Pd {
///         /// Proportional gain k_p.
///         kp: Vec3, "1/s²", NonNegative, log(1.0, 1e4);
///         /// Derivative gain k_d.
///         kd: Vec3, "1/s", NonNegative, log(0.1, 100.0);
///     }
/// }
///
/// impl Default for PdGains {
///     fn default() -> Self {
///         PdGains { kp: Vec3::repeat(48.0), kd: Vec3::repeat(12.0) }
///     }
/// }
///
/// /// u = J·(r̈ − k_p·e − k_d·ė).
/// #[derive(Debug, Clone)]
/// pub struct Pd {
///     gains: PdGains,
///     j: Mat3,
/// }
///
/// impl Law for Pd {
///     const NAME: &'static str = "pd";
///     type Gains = PdGains;
///     fn new(gains: PdGains, inertia: &Inertia) -> Result<Self, Error> {
///         gains.validate()?;
///         inertia.validate()?;
///         Ok(Pd { gains, j: inertia.matrix() })
///     }
///     fn gains(&self) -> &PdGains {
///         &self.gains
///     }
/// }
///
/// impl Controller for Pd {
///     fn update(&mut self, y: &State, r: &RefSample, _h: f64) -> Vec3 {
///         let (e, e_dot) = (angles(y) - r.r, rates(y) - r.rd);
///         self.j * (r.rdd - self.gains.kp.component_mul(&e) - self.gains.kd.component_mul(&e_dot))
///     }
///     fn reset(&mut self) {}
///     fn status(&self) -> Status {
///         Status::EMPTY
///     }
///     fn name(&self) -> &'static str {
///         Self::NAME
///     }
/// }
///
/// assert_eq!(PdGains::PARAMS[0].shape, &[3]);
/// let mut g = PdGains::default();
/// g.set("kd", &[1.0, 2.0, 3.0]).unwrap();
/// assert_eq!(g.get("kd"), Some(&[1.0, 2.0, 3.0][..]));
/// assert_eq!(g.set("ki", &[0.0; 3]).unwrap_err().to_string(), "unknown gains key; expected one of: kp, kd");
/// ```
///
/// `for Law` names the law the gains are for. A parameter line is `field: Type, "unit", Rule, search;` with `Type` one
/// of the [`Field`] types, `Rule` a [`Rule`] variant and `search` one of
/// `fixed`, `log(lo, hi)`, `lin(lo, hi)` or `lin(lo0, hi0; lo1, hi1)` (ranges
/// cycled over the values). An optional `check = expr;` after the struct
/// adds a cross-parameter rule (a function or closure `&Self -> Result`);
/// an optional `conditions = expr;` after that declares the law's stability
/// conditions (`fn(&Self, &Assumptions, &mut dyn FnMut(Condition))`).
#[macro_export]
macro_rules! gains {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident $(<const $h:ident: usize $(= $hd:literal)?>)? for $law:ty {
            $(
                $(#[doc = $doc:literal])*
                $field:ident: $ty:ty, $unit:literal, $rule:ident, $search:ident $(($($range:tt)*))?;
            )*
        }
        $(check = $check:expr;)?
        $(conditions = $conditions:expr;)?
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        $vis struct $name $(<const $h: usize $(= $hd)?>)? {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        impl $(<const $h: usize>)? $crate::controller::Gains for $name $(<$h>)? {
            const PARAMS: &'static [$crate::controller::Param] = &[
                $( $crate::controller::Param {
                    name: stringify!($field),
                    shape: <$ty as $crate::controller::Field>::SHAPE,
                    unit: $unit,
                    rule: $crate::controller::Rule::$rule,
                    search: $crate::__search!($search $(($($range)*))?),
                    doc: concat!($($doc),*),
                }, )*
            ];
            type Law = $law;
        }

        impl $(<const $h: usize>)? $crate::controller::ParamSet for $name $(<$h>)? {
            fn params(&self) -> &'static [$crate::controller::Param] {
                <Self as $crate::controller::Gains>::PARAMS
            }
            #[allow(unused_assignments)]
            fn values(&self, i: usize) -> &[f64] {
                let mut k = 0usize;
                $(
                    if i == k {
                        return $crate::controller::Field::flat(&self.$field);
                    }
                    k += 1;
                )*
                &[]
            }
            #[allow(unused_assignments)]
            fn values_mut(&mut self, i: usize) -> &mut [f64] {
                let mut k = 0usize;
                $(
                    if i == k {
                        return $crate::controller::Field::flat_mut(&mut self.$field);
                    }
                    k += 1;
                )*
                &mut []
            }
            $(
                fn check(&self) -> Result<(), $crate::Error> {
                    ($check)(self)
                }
            )?
            $(
                fn conditions(
                    &self,
                    assumptions: &$crate::controller::Assumptions,
                    each: &mut dyn FnMut($crate::controller::Condition),
                ) {
                    ($conditions)(self, assumptions, each)
                }
            )?
        }
    };
}

/// A [`Search`] from the [`gains!`](crate::gains) shorthand.
#[doc(hidden)]
#[macro_export]
macro_rules! __search {
    (fixed) => {
        None
    };
    (log($lo:expr, $hi:expr)) => {
        Some($crate::controller::Search { ranges: &[($lo, $hi)], scale: $crate::controller::Scale::Log })
    };
    (lin($($lo:expr, $hi:expr);+)) => {
        Some($crate::controller::Search { ranges: &[$(($lo, $hi)),+], scale: $crate::controller::Scale::Linear })
    };
}

/// Lists the built-in laws, one line each (`Variant(file::Law)`), declares
/// each file's module, re-exports its public items, and derives from the
/// list `ControllerKind` (names, `ALL`), `AnyGains` and `AnyController`.
/// A built-in law is generic over the scalar as its last type parameter and
/// has `with_gains(gains, inertia)` in any scalar (its [`Law`] is the `f64`
/// one), which `AnyGains::build_in` calls.
#[macro_export]
#[doc(hidden)]
macro_rules! controllers {
    ($( $(#[doc = $doc:literal])* $variant:ident($file:ident :: $name:ident $(<$($arg:ident),+>)?), )+) => {
        $crate::controllers!(@with $( $(#[doc = $doc])* $variant($file, $file::$name $(<$($arg),+>)?, $file::$name<$($($arg,)+)? T>), )+);
    };
    (@with $( $(#[doc = $doc:literal])* $variant:ident($file:ident, $law:ty, $generic:ty), )+) => {
        $(
            mod $file;
            pub use $file::*;
        )+

        /// Every built-in controller, by name.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum ControllerKind {
            $( $(#[doc = $doc])* $variant, )+
        }

        impl ControllerKind {
            /// Every built-in controller, in the order of `qtra.CONTROLLERS`.
            pub const ALL: [ControllerKind; [$(stringify!($variant)),+].len()] = [$(ControllerKind::$variant),+];

            /// The name used by the Python API and the reports ([`Law::NAME`]).
            pub const fn name(self) -> &'static str {
                match self {
                    $( ControllerKind::$variant => <$law as $crate::controller::Law>::NAME, )+
                }
            }

            /// The controller of a name, if it is one.
            pub fn from_name(name: &str) -> Option<Self> {
                ControllerKind::ALL.into_iter().find(|k| k.name() == name)
            }

            /// Its parameter table ([`Gains::PARAMS`]).
            pub const fn params(self) -> &'static [$crate::controller::Param] {
                match self {
                    $( ControllerKind::$variant =>
                        <<$law as $crate::controller::Law>::Gains as $crate::controller::Gains>::PARAMS, )+
                }
            }
        }

        /// The parameters of any built-in controller.
        // The RBF variants are a few hundred bytes; boxing them would
        // allocate, which the core never does.
        #[derive(Debug, Clone, Copy, PartialEq)]
        #[allow(clippy::large_enum_variant)]
        pub enum AnyGains {
            $( #[doc = concat!("Gains of `", stringify!($variant), "`.")]
               $variant(<$law as $crate::controller::Law>::Gains), )+
        }

        impl AnyGains {
            /// The core's hand-picked defaults of `kind` (the shipped, tuned
            /// sets live std-side and override these).
            pub fn default_for(kind: ControllerKind) -> AnyGains {
                match kind {
                    $( ControllerKind::$variant => AnyGains::$variant(Default::default()), )+
                }
            }

            /// Which controller these gains are for.
            pub fn kind(&self) -> ControllerKind {
                match self {
                    $( AnyGains::$variant(_) => ControllerKind::$variant, )+
                }
            }

            /// The controller with these gains on the nominal model of `inertia`.
            pub fn build(&self, inertia: &$crate::params::Inertia) -> Result<AnyController, $crate::Error> {
                self.build_in(inertia)
            }

            /// The controller with these gains on the nominal model of
            /// `inertia`, computing in the scalar `T` (each law's `with_gains`).
            pub fn build_in<T: $crate::Real>(
                &self,
                inertia: &$crate::params::Inertia,
            ) -> Result<AnyController<T>, $crate::Error> {
                Ok(match *self {
                    $( AnyGains::$variant(g) => AnyController::$variant(<$generic>::with_gains(g, inertia)?), )+
                })
            }
        }

        impl $crate::controller::ParamSet for AnyGains {
            fn params(&self) -> &'static [$crate::controller::Param] {
                self.kind().params()
            }
            fn values(&self, i: usize) -> &[f64] {
                match self {
                    $( AnyGains::$variant(g) => g.values(i), )+
                }
            }
            fn values_mut(&mut self, i: usize) -> &mut [f64] {
                match self {
                    $( AnyGains::$variant(g) => g.values_mut(i), )+
                }
            }
            fn check(&self) -> Result<(), $crate::Error> {
                match self {
                    $( AnyGains::$variant(g) => g.check(), )+
                }
            }
            fn conditions(
                &self,
                assumptions: &$crate::controller::Assumptions,
                each: &mut dyn FnMut($crate::controller::Condition),
            ) {
                match self {
                    $( AnyGains::$variant(g) => g.conditions(assumptions, each), )+
                }
            }
        }

        impl $crate::controller::GainSet for AnyGains {
            type Controller = AnyController;
            fn build(&self, inertia: &$crate::params::Inertia) -> Result<AnyController, $crate::Error> {
                AnyGains::build(self, inertia)
            }
            fn law(&self) -> &'static str {
                self.kind().name()
            }
        }

        /// Any built-in controller, picked at run time (the Crazyflie
        /// pattern: one signature, an enum to choose), computing in `T`.
        /// Dispatch is a `match`, no allocation.
        #[derive(Debug, Clone)]
        #[allow(clippy::large_enum_variant)]
        pub enum AnyController<T: $crate::Real = f64> {
            $( #[doc = concat!("See `", stringify!($law), "`.")] $variant($generic), )+
        }

        impl<T: $crate::Real> AnyController<T> {
            /// Which controller this is.
            pub fn kind(&self) -> ControllerKind {
                match self {
                    $( AnyController::$variant(_) => ControllerKind::$variant, )+
                }
            }
        }

        impl AnyController {
            /// Its gains.
            pub fn gains(&self) -> AnyGains {
                match self {
                    $( AnyController::$variant(c) => AnyGains::$variant(*$crate::controller::Law::gains(c)), )+
                }
            }
        }

        impl<T: $crate::Real> $crate::controller::Controller<T> for AnyController<T> {
            // Always inlined, as each law's update: out of line (the wheel,
            // with many callers) the observation crossed the call through
            // memory stored in other widths, a store-forwarding stall.
            #[inline(always)]
            fn update(
                &mut self,
                y: &$crate::StateOf<T>,
                r: &$crate::scenario::RefSample<T>,
                h: T,
            ) -> $crate::Vec3Of<T> {
                match self {
                    $( AnyController::$variant(c) => c.update(y, r, h), )+
                }
            }
            fn reset(&mut self) {
                match self {
                    $( AnyController::$variant(c) => c.reset(), )+
                }
            }
            fn status(&self) -> $crate::controller::Status<T> {
                match self {
                    $( AnyController::$variant(c) => c.status(), )+
                }
            }
            fn name(&self) -> &'static str {
                self.kind().name()
            }
            fn set_saturation(&mut self, upper: [bool; 3], lower: [bool; 3]) {
                match self {
                    $( AnyController::$variant(c) => c.set_saturation(upper, lower), )+
                }
            }
        }

        /// The parameter table of a built-in controller.
        pub fn keys_of(kind: ControllerKind) -> &'static [$crate::controller::Param] {
            kind.params()
        }
    };
}
