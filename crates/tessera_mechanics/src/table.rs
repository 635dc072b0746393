//! The interaction table: which kinds interact (Table 1), with which coefficients,
//! distinguishing pairs inside one cell from pairs across two cells.
//!
//! Coefficients are precomputed per ordered pair of kinds and per [`Relation`] at
//! set-up. A blank cell (a pair not listed) means no interaction: the neighbour
//! list never holds such pairs, so the force pass never visits them.

use serde::{Deserialize, Serialize};
use tessera_core::{KindId, KindRegistry, ParameterError, Real};

use crate::PairLaw;

/// How two particles relate through their cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    /// Both belong to the same cell (e.g. the links inside one membrane).
    SameCell = 0,
    /// Different cells, or at least one belongs to no cell (e.g. cell-cell adhesion).
    OtherCell = 1,
}

impl Relation {
    /// The relation of two packed cell ids (`CellId::NONE_PACKED` for no cell).
    #[inline]
    pub fn of(cell_i: u64, cell_j: u64) -> Self {
        if cell_i == cell_j && cell_i != tessera_core::CellId::NONE_PACKED { Self::SameCell } else { Self::OtherCell }
    }
}

/// Which relations a [`PairSpec`] applies to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RelationSelector {
    /// Both same-cell and other-cell pairs.
    #[default]
    Any,
    /// Pairs inside one cell only.
    SameCell,
    /// Pairs across two cells (or with a particle in no cell) only.
    OtherCell,
}

impl RelationSelector {
    fn relations(self) -> &'static [Relation] {
        match self {
            Self::Any => &[Relation::SameCell, Relation::OtherCell],
            Self::SameCell => &[Relation::SameCell],
            Self::OtherCell => &[Relation::OtherCell],
        }
    }
}

/// One entry of the interaction matrix: kinds `a` and `b` interact (in both
/// directions), with optional coefficient overrides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound(deserialize = "O: Deserialize<'de> + Default"))]
pub struct PairSpec<O> {
    /// Name of the first kind.
    pub a: String,
    /// Name of the second kind.
    pub b: String,
    /// Which relations the entry enables; entries for `any` apply first, so a
    /// `same_cell` or `other_cell` entry refines them.
    #[serde(default)]
    pub relation: RelationSelector,
    /// Coefficient overrides on top of the mixing rules.
    #[serde(default)]
    pub overrides: O,
}

/// The interaction matrix as written by a user or a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound(deserialize = "O: Deserialize<'de> + Default"))]
pub struct InteractionSpec<O> {
    /// The interacting pairs; a pair not listed does not interact.
    pub pairs: Vec<PairSpec<O>>,
}

impl<O: Default> InteractionSpec<O> {
    /// Every pair of the listed kinds interacts, with mixed coefficients.
    pub fn all_pairs(kinds: &[&str]) -> Self {
        let mut pairs = Vec::new();
        for (n, a) in kinds.iter().enumerate() {
            for b in &kinds[n..] {
                pairs.push(PairSpec {
                    a: (*a).into(),
                    b: (*b).into(),
                    relation: RelationSelector::Any,
                    overrides: O::default(),
                });
            }
        }
        Self { pairs }
    }

    /// Adds one pair with default coefficients (builder style).
    pub fn with_pair(mut self, a: &str, b: &str) -> Self {
        self.pairs.push(PairSpec {
            a: a.into(),
            b: b.into(),
            relation: RelationSelector::Any,
            overrides: O::default(),
        });
        self
    }
}

impl InteractionSpec<crate::PaperOverride> {
    /// Table 1 of the paper: M-M, M-C, M-P, M-BM, C-C, C-NM, NM-NM, NM-N, N-N, with
    /// the spread-cell adhesion of Fig 3c on M-BM (k^a = 1e-11 N/m, delta = 3 um).
    pub fn paper() -> Self {
        let plain =
            [("M", "M"), ("M", "C"), ("M", "P"), ("C", "C"), ("C", "NM"), ("NM", "NM"), ("NM", "N"), ("N", "N")];
        let mut spec = Self { pairs: Vec::new() };
        for (a, b) in plain {
            spec = spec.with_pair(a, b);
        }
        spec.pairs.push(PairSpec {
            a: "M".into(),
            b: "BM".into(),
            relation: RelationSelector::Any,
            overrides: crate::PaperOverride {
                attraction_stiffness: Some(1.0e-11),
                influence_radius: Some(3.0e-6),
                ..Default::default()
            },
        });
        spec
    }
}

/// Precomputed coefficients for every ordered kind pair and relation.
#[derive(Clone, Debug)]
pub struct InteractionTable<L: PairLaw> {
    kinds: usize,
    entries: Vec<Option<L::Coefficients>>,
    /// Per entry, whether the reverse direction has equal coefficients (the
    /// force pass then evaluates the law once for both particles).
    mirrored: Vec<bool>,
    /// Largest range (over relations and directions) per unordered kind pair.
    pair_range: Vec<Option<Real>>,
    max_range: Real,
    /// The coefficients every pair shares, when every kind pair in every
    /// relation interacts through the same ones (a one-material scene).
    uniform: Option<L::Coefficients>,
}

impl<L: PairLaw> InteractionTable<L> {
    /// Mixes and overrides the coefficients of every listed pair.
    ///
    /// ```
    /// use tessera_core::KindRegistry;
    /// use tessera_mechanics::{InteractionSpec, InteractionTable, PaperLaw, Relation};
    /// let kinds = KindRegistry::paper();
    /// let table = InteractionTable::build(&PaperLaw::default(), &kinds, &InteractionSpec::paper()).unwrap();
    /// let (m, n) = (kinds.id("M").unwrap(), kinds.id("N").unwrap());
    /// assert!(table.get(m, m, Relation::SameCell).is_some());
    /// assert!(table.get(m, n, Relation::OtherCell).is_none()); // blank in Table 1
    /// ```
    pub fn build(law: &L, kinds: &KindRegistry, spec: &InteractionSpec<L::Override>) -> Result<Self, ParameterError> {
        let n = kinds.len();
        let mut entries: Vec<Option<L::Coefficients>> = vec![None; n * n * 2];
        let ordered = spec
            .pairs
            .iter()
            .enumerate()
            .filter(|(_, p)| p.relation == RelationSelector::Any)
            .chain(spec.pairs.iter().enumerate().filter(|(_, p)| p.relation != RelationSelector::Any));
        for (index, pair) in ordered {
            let field = format!("interactions.pairs[{index}]");
            let lookup = |name: &str, which: &str| {
                kinds.id(name).ok_or_else(|| {
                    ParameterError::new(format!("{field}.{which}"), format!("{name:?}"), "names no registered kind")
                })
            };
            let (a, b) = (lookup(&pair.a, "a")?, lookup(&pair.b, "b")?);
            for &relation in pair.relation.relations() {
                for (i, j) in [(a, b), (b, a)] {
                    let slot = &mut entries[Self::index(n, i, j, relation)];
                    let mut coeff = match slot {
                        Some(c) => *c,
                        None => law
                            .mix(kinds.get(i), kinds.get(j), crate::Pairing::new(i == j, relation))
                            .map_err(|e| ParameterError::new(field.clone(), e.value, e.rule))?,
                    };
                    law.apply_override(&mut coeff, &pair.overrides, &format!("{field}.overrides"))?;
                    *slot = Some(coeff);
                }
            }
        }
        let mut pair_range = vec![None; n * n];
        let mut max_range: Real = 0.0;
        for i in 0..n {
            for j in 0..n {
                let mut range: Option<Real> = None;
                for relation in [Relation::SameCell, Relation::OtherCell] {
                    for (p, q) in [(i, j), (j, i)] {
                        if let Some(c) = &entries[Self::index(n, KindId(p as u16), KindId(q as u16), relation)] {
                            let r = law.range(c);
                            range = Some(range.map_or(r, |old: Real| old.max(r)));
                        }
                    }
                }
                if let Some(r) = range {
                    max_range = max_range.max(r);
                }
                pair_range[i * n + j] = range;
            }
        }
        let mirrored = (0..entries.len())
            .map(|index| {
                let (pair, relation) = (index / 2, index % 2);
                let reverse = ((pair % n) * n + pair / n) * 2 + relation;
                entries[index].is_some() && entries[index] == entries[reverse]
            })
            .collect();
        let uniform = match entries.first() {
            Some(Some(first)) if entries.iter().all(|e| e.as_ref() == Some(first)) => Some(*first),
            _ => None,
        };
        Ok(Self { kinds: n, entries, mirrored, pair_range, max_range, uniform })
    }

    #[inline]
    fn index(n: usize, i: KindId, j: KindId, relation: Relation) -> usize {
        (i.index() * n + j.index()) * 2 + relation as usize
    }

    /// Coefficients for the force on a particle of kind `i` from one of kind `j`.
    #[inline]
    pub fn get(&self, i: KindId, j: KindId, relation: Relation) -> Option<&L::Coefficients> {
        self.entries[Self::index(self.kinds, i, j, relation)].as_ref()
    }

    /// Coefficients by raw packed kind indices.
    #[inline]
    pub fn get_packed(&self, i: u16, j: u16, relation: Relation) -> Option<&L::Coefficients> {
        self.entries[(i as usize * self.kinds + j as usize) * 2 + relation as usize].as_ref()
    }

    /// Both directions of a pair by raw packed kind indices: the coefficients
    /// for the force on `i` from `j`, for the force on `j` from `i`, and
    /// whether they are equal (the force is then one evaluation, equal and
    /// opposite). `None` when the pair does not interact in `relation`.
    #[inline]
    pub fn pair_packed(
        &self,
        i: u16,
        j: u16,
        relation: Relation,
    ) -> Option<(&L::Coefficients, &L::Coefficients, bool)> {
        let (i, j) = (i as usize, j as usize);
        let forward = (i * self.kinds + j) * 2 + relation as usize;
        let backward = (j * self.kinds + i) * 2 + relation as usize;
        match (&self.entries[forward], &self.entries[backward]) {
            (Some(a), Some(b)) => Some((a, b, self.mirrored[forward])),
            _ => None,
        }
    }

    /// The coefficients of every pair, when all kinds in both relations share
    /// them: the force pass then needs neither kind nor cell of a partner.
    ///
    /// ```
    /// use tessera_core::KindRegistry;
    /// use tessera_mechanics::{InteractionSpec, InteractionTable, PaperLaw};
    /// let kinds = KindRegistry::paper();
    /// let law = PaperLaw::default();
    /// // Table 1 leaves pairs blank and mixes kinds: no uniform coefficients
    /// assert!(InteractionTable::build(&law, &kinds, &InteractionSpec::paper()).unwrap().uniform().is_none());
    /// ```
    #[inline]
    pub fn uniform(&self) -> Option<&L::Coefficients> {
        self.uniform.as_ref()
    }

    /// The largest gap beyond contact at which kinds `i` and `j` interact in any
    /// relation or direction; `None` for a blank pair.
    #[inline]
    pub fn pair_range(&self, i: u16, j: u16) -> Option<Real> {
        self.pair_range[i as usize * self.kinds + j as usize]
    }

    /// The largest range of any pair, m.
    pub fn max_range(&self) -> Real {
        self.max_range
    }

    /// Number of kinds the table covers.
    pub fn kinds(&self) -> usize {
        self.kinds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{PaperLaw, PaperOverride};
    use tessera_core::KindParams;

    #[test]
    fn one_kind_shares_its_coefficients_and_two_kinds_do_not() {
        let paper = KindRegistry::paper();
        let c = paper.get(paper.id("C").unwrap()).clone();
        let law = PaperLaw::default();
        let mut one = KindRegistry::empty();
        let a = one.register(KindParams { name: "A".into(), ..c.clone() }).unwrap();
        let table = InteractionTable::build(&law, &one, &InteractionSpec::all_pairs(&["A"])).unwrap();
        assert_eq!(table.uniform(), table.get(a, a, Relation::OtherCell));
        // two kinds of one material differ: F^a acts within a kind only (eq 1)
        let mut two = one.clone();
        two.register(KindParams { name: "B".into(), ..c }).unwrap();
        let both = InteractionTable::build(&law, &two, &InteractionSpec::all_pairs(&["A", "B"])).unwrap();
        assert!(both.uniform().is_none());
        // and a kind left without partners is a blank pair
        let blank = InteractionTable::build(&law, &two, &InteractionSpec::all_pairs(&["A"])).unwrap();
        assert!(blank.uniform().is_none());
    }

    #[test]
    fn table1_is_symmetric_and_blank_where_the_paper_is() {
        let kinds = KindRegistry::paper();
        let table = InteractionTable::build(&PaperLaw::default(), &kinds, &InteractionSpec::paper()).unwrap();
        let names = ["M", "C", "NM", "N", "P", "BM"];
        let interacting = |a: &str, b: &str| {
            let listed = [
                ("M", "M"),
                ("M", "C"),
                ("M", "P"),
                ("M", "BM"),
                ("C", "C"),
                ("C", "NM"),
                ("NM", "NM"),
                ("NM", "N"),
                ("N", "N"),
            ];
            listed.iter().any(|&(x, y)| (x == a && y == b) || (x == b && y == a))
        };
        for a in names {
            for b in names {
                let (i, j) = (kinds.id(a).unwrap(), kinds.id(b).unwrap());
                assert_eq!(table.get(i, j, Relation::OtherCell).is_some(), interacting(a, b), "{a}-{b}");
                assert_eq!(table.pair_range(i.0, j.0).is_some(), interacting(a, b));
            }
        }
        let (m, bm) = (kinds.id("M").unwrap(), kinds.id("BM").unwrap());
        let c = table.get(m, bm, Relation::OtherCell).unwrap();
        assert_eq!(c.attraction_stiffness, 1e-11);
        assert_eq!(c.influence_radius, 3e-6);
        assert_eq!(c.attraction_force, 0.0);
    }

    #[test]
    fn relation_specific_entries_refine_any() {
        let kinds = KindRegistry::paper();
        let mut spec = InteractionSpec::<PaperOverride>::all_pairs(&["M"]);
        spec.pairs.insert(
            0,
            PairSpec {
                a: "M".into(),
                b: "M".into(),
                relation: RelationSelector::OtherCell,
                overrides: PaperOverride {
                    attraction_stiffness: Some(5e-10),
                    influence_radius: Some(0.2e-6),
                    ..Default::default()
                },
            },
        );
        let table = InteractionTable::build(&PaperLaw::default(), &kinds, &spec).unwrap();
        let m = kinds.id("M").unwrap();
        assert_eq!(table.get(m, m, Relation::SameCell).unwrap().attraction_stiffness, 5e-9);
        assert_eq!(table.get(m, m, Relation::OtherCell).unwrap().attraction_stiffness, 5e-10);
        assert_eq!(table.get(m, m, Relation::OtherCell).unwrap().influence_radius, 0.2e-6);
        assert_eq!(table.pair_range(m.0, m.0), Some(2e-6));
    }

    #[test]
    fn unknown_kind_names_the_field() {
        let kinds = KindRegistry::paper();
        let spec = InteractionSpec::<PaperOverride>::all_pairs(&["M"]).with_pair("M", "Q");
        let err = InteractionTable::build(&PaperLaw::default(), &kinds, &spec).unwrap_err();
        assert_eq!(err.field, "interactions.pairs[1].b");
        assert_eq!(err.value, "\"Q\"");
    }

    #[test]
    fn bad_override_names_the_field() {
        let kinds = KindRegistry::paper();
        let mut spec = InteractionSpec::<PaperOverride>::all_pairs(&["C"]);
        spec.pairs[0].overrides.influence_radius = Some(-1.0);
        let err = InteractionTable::build(&PaperLaw::default(), &kinds, &spec).unwrap_err();
        assert_eq!(err.field, "interactions.pairs[0].overrides.influence_radius");
    }
}
