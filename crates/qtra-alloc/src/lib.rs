//! # qtra-alloc
//!
//! Constrained control allocation of the quad tilt-rotor on clarabel:
//! [`SocpAllocator`], the second-order-cone program (module [`socp`]), an
//! [`Allocator`](qtra_core::allocation::Allocator) like the core's
//! [`FastAllocator`](qtra_core::allocation::FastAllocator), which is also its
//! fallback; and the choice between the two at run time ([`AllocatorKind`],
//! [`AnyAllocator`], and [`plant`], a plant flown by the chosen one).

#![warn(missing_docs)]

pub mod any;
pub mod socp;

pub use any::{plant, AllocatorKind, AnyAllocator, NOMINAL_HAS_NO_ALLOCATOR};
pub use qtra_core::Error;
pub use socp::{SocpAllocator, SocpSettings, SolveInfo, ACCEPT_VIOLATION, ALLOWED_STATUSES, EXACT, TRY_EXACT};
