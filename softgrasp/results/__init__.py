"""What results are made of, below the experiments that produce them and the figures that draw
them (both import from here, never the other way):

- ``stats``: success rates with Wilson score intervals;
- ``paper_numbers``: the paper's own reported numbers, for comparison;
- ``outcomes``: a results row's outcome class, rows by configuration, grasp and assembly rates;
- ``finger_masks``: the finger classifier's depth labels, the mask ablation's masks, and the
  records of its training views and held-out evaluations.
"""
