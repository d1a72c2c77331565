//! The allocator chosen at run time: [`AllocatorKind`] names the allocators
//! (`"fast"`, `"socp"`, as the Python API's `allocator=` argument),
//! [`AnyAllocator`] is either, and [`plant`] builds a plant flown by one.

use qtra_core::allocation::{Allocation, Allocator, Effectiveness, FastAllocator, Limits, Wrench};
use qtra_core::params::Params;
use qtra_core::plant::{AnyPlant, NominalPlant, PlantKind, RigidBodyPlant};
use qtra_core::scenario::Scenario;
use qtra_core::Error;

use crate::socp::{SocpAllocator, SocpSettings};

/// The allocators, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AllocatorKind {
    /// [`FastAllocator`]: pseudo-inverse with priority desaturation, no heap.
    Fast,
    /// [`SocpAllocator`]: the constrained optimum on clarabel.
    Socp,
}

impl AllocatorKind {
    /// Every allocator.
    pub const ALL: [AllocatorKind; 2] = [AllocatorKind::Fast, AllocatorKind::Socp];

    /// The name used by the Python API (`allocator=`, `method=`).
    pub const fn name(self) -> &'static str {
        match self {
            AllocatorKind::Fast => "fast",
            AllocatorKind::Socp => "socp",
        }
    }

    /// The allocator of a name, if it is one.
    pub fn from_name(name: &str) -> Option<Self> {
        AllocatorKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Either allocator, picked at run time; dispatch is a `match`.
#[derive(Debug)]
// The fast allocator stays inline (its tables are the real-time path's and
// sit beside the plant's state); the SOCP, larger still, is boxed.
#[allow(clippy::large_enum_variant)]
pub enum AnyAllocator {
    /// See [`FastAllocator`].
    Fast(FastAllocator),
    /// See [`SocpAllocator`].
    Socp(Box<SocpAllocator>),
}

impl AnyAllocator {
    /// Allocator `kind` for aircraft `params`, all rotors working. The SOCP
    /// gets [`SocpSettings::SIMULATION`].
    pub fn new(kind: AllocatorKind, params: &Params) -> Result<Self, Error> {
        Ok(match kind {
            AllocatorKind::Fast => AnyAllocator::Fast(FastAllocator::from_params(params)?),
            AllocatorKind::Socp => {
                AnyAllocator::Socp(Box::new(SocpAllocator::new(params, None, SocpSettings::SIMULATION)?))
            }
        })
    }

    /// Which allocator this is.
    pub fn kind(&self) -> AllocatorKind {
        match self {
            AnyAllocator::Fast(_) => AllocatorKind::Fast,
            AnyAllocator::Socp(_) => AllocatorKind::Socp,
        }
    }
}

macro_rules! dispatch {
    ($self:expr, $a:ident => $body:expr) => {
        match $self {
            AnyAllocator::Fast($a) => $body,
            AnyAllocator::Socp($a) => $body,
        }
    };
}

impl Allocator for AnyAllocator {
    fn set_effectiveness(&mut self, eff: Effectiveness, limits: Limits) -> Result<(), Error> {
        dispatch!(self, a => a.set_effectiveness(eff, limits))
    }
    fn set_failed(&mut self, failed: Option<usize>) -> Result<(), Error> {
        dispatch!(self, a => a.set_failed(failed))
    }
    fn effectiveness(&self) -> &Effectiveness {
        dispatch!(self, a => a.effectiveness())
    }
    fn limits(&self) -> &Limits {
        dispatch!(self, a => a.limits())
    }
    fn failed(&self) -> Option<usize> {
        dispatch!(self, a => a.failed())
    }
    #[inline]
    fn allocate(&mut self, wrench: &Wrench) -> Result<Allocation, Error> {
        dispatch!(self, a => a.allocate(wrench))
    }
}

/// Plant `kind` of aircraft `params` in `scenario`, the rigid body flown by
/// `allocator` (`None`: the fast allocator, today's results bit for bit).
/// The nominal plant has no rotors: an explicit allocator there is refused
/// with an error naming `allocator`.
pub fn plant(
    kind: PlantKind,
    allocator: Option<AllocatorKind>,
    params: &Params,
    scenario: &Scenario,
) -> Result<AnyPlant<AnyAllocator>, Error> {
    match (kind, allocator) {
        (PlantKind::Nominal, None) => Ok(AnyPlant::Nominal(NominalPlant::new(params, scenario)?)),
        (PlantKind::Nominal, Some(_)) => Err(NOMINAL_HAS_NO_ALLOCATOR),
        (PlantKind::RigidBody, allocator) => {
            let allocator = AnyAllocator::new(allocator.unwrap_or(AllocatorKind::Fast), params)?;
            Ok(AnyPlant::RigidBody(RigidBodyPlant::with_allocator(params, scenario, allocator)?))
        }
    }
}

/// What [`plant`] says to an allocator on the nominal plant.
pub const NOMINAL_HAS_NO_ALLOCATOR: Error = Error::UnknownName {
    arg: "allocator",
    expected: "none on the nominal plant, which has no rotors (fast and socp fly plant rigid_body)",
};
