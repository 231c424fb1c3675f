"""Verdicts about the paper over a declared multiverse of plausible generators, not one world.

A *world* is one setting of the generator knobs the paper does not fix (person variability,
sensor difficulty, motion amplitude, training persons, tests per person, anatomy and tracker
noise); a multiverse is a seeded space-filling design over their ranges
(:func:`repro.multiverse.design.design`, ``scipy.stats.qmc`` Sobol or Latin hypercube). Each world is run with the
paper's protocol for several replicate seeds, each replicate one experiment of the paper's size.

**Conditioning, not calibration** (:func:`repro.multiverse.conditioning.condition`). The paper's Table III training
silhouettes (0.6244 GMM, 0.6081 baseline) are an observation of the paper's world. A world is
*accepted* when a paper-sized experiment in it makes that observation plausible: rejection ABC
whose tolerance is the world's own predictive spread -- the normal-theory 95 % prediction region
of one new experiment from the world's ``n`` replicates of the ``k`` conditioning statistics
(mean ``m``, sample covariance ``S``): accepted iff
``(n (n - k)) / (k (n - 1) (n + 1)) * (y - m)' S^-1 (y - m) <= F_{0.95}(k, n - k)``
(Hotelling's prediction region; the p-value of the same F statistic is reported, and
``exp(-d2 / 2)`` as the Gaussian kernel weight, for information only). Nothing is tuned: the
tolerance follows from each world's replicates and the level ``1 - ALPHA``
(:data:`repro.claims.estimands.ALPHA`).

**Posterior-predictive checks** (:func:`repro.multiverse.verdicts.judge_multiverse`). Every other measured claim is judged
by the rules of :mod:`repro.claims` (:func:`repro.claims.judge_claims`, Holm beside them) on the
replicates of all accepted worlds pooled: the predictive distribution of ONE paper-sized
experiment whose world is drawn from the accepted worlds (every accepted world contributes the
same number of seeds, so the pool weighs the worlds equally).

**Robust or world-dependent** (:func:`repro.multiverse.verdicts.robustness`). Per measured claim, the share of accepted
worlds giving each verdict (each world judged alone, raw verdict); *robust* when one verdict
holds in at least :data:`~repro.multiverse.verdicts.ROBUST_SHARE` of them, else *depends on the world*, with the knob that
decides it: the knob of largest impurity importance in a depth-:data:`~repro.multiverse.verdicts.TREE_DEPTH`
scikit-learn decision tree of the per-world verdict on the knob values (``random_state=0``;
ties by knob order), and the tree's first split.

The core of the multiverse, in the order a multiverse runs: :mod:`~repro.multiverse.design` (the
knobs and the worlds), :mod:`~repro.multiverse.conditioning` (which worlds the paper's Table III
makes plausible), :mod:`~repro.multiverse.verdicts` (every claim pooled and per world). Arrays, dicts
and :class:`~repro.config.multiverse.MultiverseConfig`; no Hydra, no files.
"""
