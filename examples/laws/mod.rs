//! Control laws added outside the core, one line each in [`laws!`] below.
//! Every program that includes this module (`#[path]`) flies every law listed
//! here: the `own_controller` example (simulation, metrics, MCAP log,
//! tuning), the control-loop bench (`benches/control_loop.rs`) and the test
//! `tests/own_controller.rs`. See `docs/ADDING_A_CONTROLLER.md`.

use qtra::core::controller::Law;

/// Something done once per listed law (the bench, the example and the test
/// each implement it).
pub trait Visit {
    /// Called with each law's type.
    fn visit<L: Law>(&mut self);
}

macro_rules! laws {
    ($($file:ident::$law:ident),* $(,)?) => {
        $(pub mod $file;)*

        /// Calls `v.visit::<L>()` for every listed law, in list order.
        pub fn for_each(v: &mut impl Visit) {
            $(v.visit::<$file::$law>();)*
        }
    };
}

laws! {
    pd_feedforward::PdFf,
}
