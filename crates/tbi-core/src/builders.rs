//! The `with_*` setters of the option structs, written once: the structs are
//! `#[non_exhaustive]`, so code outside the crate builds them as `Options::default().with_dt(…)`.

/// `with_setters!(Type { /// doc  with_field => field: T, … })` adds, for each entry, a
/// `#[must_use] pub fn with_field(self, field: T) -> Self` that sets the field.
macro_rules! with_setters {
    ($ty:ty { $( $(#[$doc:meta])* $setter:ident => $field:ident : $t:ty ),* $(,)? }) => {
        impl $ty {
            $(
                $(#[$doc])*
                #[must_use]
                pub fn $setter(mut self, $field: $t) -> Self {
                    self.$field = $field;
                    self
                }
            )*
        }
    };
}
