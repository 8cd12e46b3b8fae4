"""The paper's figures, by family.

* :mod:`.gravity`: Figs. 3-7, the gravity-driven regime; :mod:`.vibration`: Figs. 8-13,
  the vibration-driven regime. Each ``figNN(sweep, hstop, fits, outdir, formats)`` writes
  ``outdir/figNN.png`` and ``.pdf``; :mod:`.registry` names them (``FIGURES``), says what
  each needs from a study's grid, holds the captions and draws them all (``make_all``).
* :mod:`.phase`: Fig. 1 measured; :mod:`.particles`: Fig. 2 from one snapshot;
  :mod:`.ladder`: the fidelity ladder; :mod:`.ablation`: the ablation study.
* :mod:`.style`: the style every figure is drawn in (rc settings, colours, notes, legends)
  and the writer of every figure file; :mod:`.common`: what Figs. 3-13 read from the
  datasets; :mod:`.panels`: the profile panels both regimes draw.

Conventions of Figs. 3-13: axes as in the paper (z/d, v/√(gd), σ/(ρgd), T/(gd) ...), the
paper's numbers from :mod:`granflow.core.paper_values`, legends from the law registry
(:meth:`granflow.analysis.laws.Law.legend`). A fitted curve is drawn only where its fit
converged, a failed fit writes "fit failed" and its reason; runs that were not steady are
hollow and dashed; a panel without data says so. Where the paper names one N (Fig. 4a-b,
Fig. 13) the nearest available scene is drawn, and the panel says which.
"""
