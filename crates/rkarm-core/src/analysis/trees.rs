//! Rooted trees and the order conditions of Runge-Kutta methods (Butcher).
//!
//! Trees are generated once, by order, each as a root with a multiset of
//! subtrees. Every tree t of order > 1 is stored with its unique decomposition
//! t = u * v (Butcher's product: v grafted onto the root of u, v the last child
//! of t in index order), so that the stage vector of t is
//! Phi(t) = Phi(u) .* (A Phi(v)) and the elementary weight is b . Phi(t).
//! Reference: J. C. Butcher, Numerical Methods for ODEs, 2nd ed., 2008, ch. 3;
//! Hairer, Norsett, Wanner, Solving ODEs I, sec. II.2.

/// One rooted tree.
#[derive(Debug, Clone)]
pub struct Tree {
    /// Number of nodes |t|.
    pub order: usize,
    /// Indices of the children (subtrees at the root), non-decreasing.
    pub children: Vec<usize>,
    /// Decomposition t = u * v; `None` for the single node.
    pub split: Option<(usize, usize)>,
    /// Density gamma(t).
    pub gamma: u128,
    /// Symmetry sigma(t).
    pub sigma: u128,
}

/// All rooted trees up to some order, with index ranges per order.
#[derive(Debug, Clone)]
pub struct TreeSet {
    pub trees: Vec<Tree>,
    /// `starts[p]..starts[p + 1]` are the indices of the trees of order p (p >= 1).
    starts: Vec<usize>,
}

impl TreeSet {
    /// Every rooted tree with at most `max_order` nodes.
    pub fn up_to(max_order: usize) -> TreeSet {
        TreeSet::up_to_cancellable(max_order, &|| false).expect("never cancelled")
    }

    /// The same, asking `cancel` now and then (per tree u grafted onto) whether
    /// to stop; `None` if it said yes. Order 15 alone has 87811 trees.
    pub fn up_to_cancellable(max_order: usize, cancel: &dyn Fn() -> bool) -> Option<TreeSet> {
        let mut set = TreeSet {
            trees: vec![Tree { order: 1, children: vec![], split: None, gamma: 1, sigma: 1 }],
            starts: vec![0, 0, 1],
        };
        for n in 2..=max_order {
            set.add_order(n, cancel)?;
        }
        set.starts.truncate(max_order.max(1) + 2);
        Some(set)
    }

    fn add_order(&mut self, n: usize, cancel: &dyn Fn() -> bool) -> Option<()> {
        let mut new = Vec::new();
        for k in 1..n {
            if cancel() {
                return None;
            }
            for ui in self.range(k) {
                let u = &self.trees[ui];
                let min_v = u.children.last().copied().unwrap_or(0);
                for vi in self.range(n - k) {
                    if vi < min_v {
                        continue;
                    }
                    let mut children = u.children.clone();
                    children.push(vi);
                    let gamma = (n as u128) * (u.gamma / u.order as u128) * self.trees[vi].gamma;
                    let sigma = self.symmetry(&children);
                    new.push(Tree { order: n, children, split: Some((ui, vi)), gamma, sigma });
                }
            }
        }
        self.trees.extend(new);
        self.starts.push(self.trees.len());
        Some(())
    }

    fn symmetry(&self, children: &[usize]) -> u128 {
        let mut sigma = 1u128;
        let mut i = 0;
        while i < children.len() {
            let mut m = 1;
            while i + m < children.len() && children[i + m] == children[i] {
                m += 1;
            }
            let s = self.trees[children[i]].sigma;
            for f in 1..=m as u128 {
                sigma *= s * f;
            }
            i += m;
        }
        sigma
    }

    /// Indices of the trees of order p.
    pub fn range(&self, p: usize) -> std::ops::Range<usize> {
        if p == 0 || p + 1 >= self.starts.len() {
            return 0..0;
        }
        self.starts[p]..self.starts[p + 1]
    }

    pub fn max_order(&self) -> usize {
        self.starts.len() - 2
    }

    /// Butcher's bracket notation: `τ`, `[τ]`, `[τ^2]`, `[[τ] τ]` ...
    pub fn name(&self, i: usize) -> String {
        let t = &self.trees[i];
        if t.children.is_empty() {
            return "τ".to_string();
        }
        let mut parts = Vec::new();
        let mut j = 0;
        while j < t.children.len() {
            let mut m = 1;
            while j + m < t.children.len() && t.children[j + m] == t.children[j] {
                m += 1;
            }
            let child = self.name(t.children[j]);
            parts.push(if m > 1 { format!("{child}^{m}") } else { child });
            j += m;
        }
        format!("[{}]", parts.join(" "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_match_oeis_a000081() {
        let set = TreeSet::up_to(10);
        let counts: Vec<usize> = (1..=10).map(|p| set.range(p).len()).collect();
        assert_eq!(counts, vec![1, 1, 2, 4, 9, 20, 48, 115, 286, 719]);
    }

    #[test]
    fn densities_and_symmetries_satisfy_the_identity() {
        // sum over trees of order p of p! / (sigma gamma) = 1 (the number of
        // monotone labellings, alpha(t) = p!/(sigma gamma), counts the p!/p!
        // ... ) -- concretely: sum_t alpha(t) = (p-1)!, A000142 shifted.
        let set = TreeSet::up_to(9);
        for p in 1..=9usize {
            let fact: u128 = (1..=p as u128).product();
            let total: u128 = set.range(p).map(|i| fact / (set.trees[i].sigma * set.trees[i].gamma)).sum();
            assert_eq!(total, fact / p as u128, "order {p}");
        }
    }

    #[test]
    fn names_of_small_trees() {
        let set = TreeSet::up_to(4);
        let names: Vec<String> = (0..set.trees.len()).map(|i| set.name(i)).collect();
        assert_eq!(names[0], "τ");
        assert_eq!(names[1], "[τ]");
        assert!(names.contains(&"[τ^2]".to_string()));
        assert!(names.contains(&"[[τ]]".to_string()));
        assert!(names.contains(&"[[[τ]]]".to_string()));
        assert!(names.contains(&"[τ [τ]]".to_string()));
    }
}
