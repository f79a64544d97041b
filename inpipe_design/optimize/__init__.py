"""Design optimization: the best design that passes every margin (``inpipe optimize``, docs/optimize.md).

``spec`` checks the YAML spec, ``evaluate`` evaluates a batch of candidates (the one adapter to the step
evaluators), ``solver`` runs SLSQP or differential evolution on the batches, ``diagnose`` says in words why no
candidate passes, ``outputs`` writes the folder, ``runner`` ties them together with the verify run.
"""
