//! How the stepper looks at its links' gaps: which links have one, a gap linear in q evaluated
//! in line rather than through the link's dynamic call (the rig's four end stops, looked at in
//! every step and again after each projection of the contact), and sets of links as bits.

use crate::contact::{Link, LinkInput, SparseRow};

/// The most links an integrator takes: a [`LinkSet`] is one word.
pub const MAX_LINKS: usize = 64;

/// How a link's gap is evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Gap {
    /// No gap at any position: an always-active law (guidance friction).
    Never,
    /// g_N = w_N · q + g0 ([`Link::linear_gap`]), the same operations as the link's own gap.
    Linear(SparseRow, f64),
    /// Through [`Link::gap`].
    Call,
}

impl Gap {
    /// The form of a link's gap; `at_rest` decides whether it has one ([`Link::gap`]'s doc:
    /// `None` holds at every position or at none).
    pub(super) fn of(link: &dyn Link, at_rest: &LinkInput) -> Self {
        match (link.gap(at_rest), link.linear_gap()) {
            (None, _) => Self::Never,
            (Some(_), Some((normal, offset))) => Self::Linear(normal, offset),
            (Some(_), None) => Self::Call,
        }
    }

    /// The gap of `link` (the link this form was taken of) at these positions [m].
    #[inline]
    pub(super) fn at(&self, link: &dyn Link, input: &LinkInput) -> Option<f64> {
        match self {
            Self::Never => None,
            Self::Linear(normal, offset) => Some(normal.dot(input.q) + offset),
            Self::Call => link.gap(input),
        }
    }
}

/// A set of links by index, below [`MAX_LINKS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(super) struct LinkSet(u64);

impl LinkSet {
    /// The links whose index satisfies `member`, of `links` links.
    pub(super) fn from_fn(links: usize, member: impl Fn(usize) -> bool) -> Self {
        Self((0..links).filter(|&a| member(a)).fold(0, |bits, a| bits | 1 << a))
    }

    /// The smallest member at `from` or above, taken out of the set.
    #[inline]
    pub(super) fn take_from(&mut self, from: usize) -> Option<usize> {
        let above = self.0.checked_shr(from as u32).unwrap_or(0);
        (above != 0).then(|| {
            let a = from + above.trailing_zeros() as usize;
            self.0 &= !(1 << a);
            a
        })
    }

    /// Adds the members of `other`.
    #[inline]
    pub(super) fn insert_all(&mut self, other: Self) {
        self.0 |= other.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{LinearContact, LinearFriction, RingContact};
    use proptest::prelude::*;

    fn stop(dof: usize, sign: f64, offset: f64) -> LinearContact {
        LinearContact {
            name: "stop".into(),
            normal: SparseRow::new(&[(dof, sign)]),
            gap_offset: offset,
            tangent: None,
            mu: 0.0,
            restitution: 0.0,
        }
    }

    #[test]
    fn each_link_kind_gets_its_form() {
        let at_rest = LinkInput { q: &[0.0; 4], spin: 0.0 };
        let friction = LinearFriction { name: "g".into(), row: SparseRow::new(&[(2, 1.0)]), force_limit: 1.0 };
        let contact = RingContact {
            name: "c".into(),
            rotor: (0, 1),
            ring: Some((2, 3)),
            clearance: 1e-3,
            radius: 0.05,
            mu: 0.1,
            restitution: 0.0,
        };
        assert_eq!(Gap::of(&friction, &at_rest), Gap::Never);
        assert_eq!(Gap::of(&contact, &at_rest), Gap::Call);
        assert_eq!(Gap::of(&stop(2, -1.0, 2e-3), &at_rest), Gap::Linear(SparseRow::new(&[(2, -1.0)]), 2e-3));
    }

    #[test]
    fn a_set_gives_its_members_in_order_from_where_it_is_asked() {
        let mut set = LinkSet::from_fn(64, |a| [0, 5, 63].contains(&a));
        assert_eq!(set.take_from(1), Some(5));
        assert_eq!(set.take_from(6), Some(63));
        assert_eq!(set.take_from(6), None);
        set.insert_all(LinkSet::from_fn(8, |a| a == 7));
        assert_eq!(set.take_from(0), Some(0));
        assert_eq!(set.take_from(0), Some(7));
        assert_eq!(set.take_from(0), None);
        assert_eq!(set.take_from(64), None);
    }

    #[test]
    fn more_links_than_a_set_holds_are_an_error_that_counts_them() {
        use crate::spin::SpinSchedule;
        use crate::timestepping::{LinearSystem, MoreauJean, StepError, TimeSteppingParameters};
        let links = |k: usize| (0..k).map(|_| Box::new(stop(0, 1.0, 1e-3)) as Box<dyn Link>).collect();
        let build = |k| {
            let system = LinearSystem::with_mass(&[1.0]);
            MoreauJean::new(TimeSteppingParameters::default(), system, vec![], links(k), SpinSchedule::Constant(0.0))
        };
        assert!(build(MAX_LINKS).is_ok());
        let error = build(MAX_LINKS + 1).unwrap_err();
        assert!(matches!(error, StepError::TooManyLinks { links: 65 }), "{error:?}");
        assert_eq!(error.to_string(), "65 links, more than the integrator takes (64)");
    }

    proptest! {
        /// The in-line gap of a linear contact has the bits of the link's own.
        #[test]
        fn the_in_line_linear_gap_is_the_links(
            q in proptest::collection::vec(-1e-2..1e-2f64, 4),
            dofs in proptest::collection::vec((0..4usize, -2.0..2.0f64), 1..=4),
            offset in -1e-3..1e-3f64,
        ) {
            let link = LinearContact { normal: SparseRow::new(&dofs), ..stop(0, 1.0, offset) };
            let input = LinkInput { q: &q, spin: 0.0 };
            let form = Gap::of(&link, &LinkInput { q: &[0.0; 4], spin: 0.0 });
            prop_assert_eq!(form.at(&link, &input).map(f64::to_bits), link.gap(&input).map(f64::to_bits));
        }
    }
}
