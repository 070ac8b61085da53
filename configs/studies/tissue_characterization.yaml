# Tissue force characterization (seed slide 95, Uneri et al., BioRob 2010): a constant tip force
# on the grasped membrane flap, stepped from 1 to 10 mN by 1 mN every 10 s (the force_steps
# protocol of configs/sessions/tissue_force_protocol.yaml), the tool's position giving the
# strain. Repeated over the membrane's variability (docs/tissue.md): its stiffness (the tension
# law's stretch scale: E x 0.7, 1 and 1.4 at an unchanged toe force, 2 mN) and its adhesion
# (uniform, or the lognormal field of CV 0.3 and 1 mm correlation length, its seed 1). One
# trial per cell (the sensors' noise is the seed's part, the variability the cells'; 6 trials
# of 100 s fit the 6-minute budget with 2 workers): every trace is kept, and the tissue_curve plot draws
# each curve with its toe, linear and failure regions found from the data
# (docs/study_tissue_characterization.md). The seed gives no figures, only the curve's shape.
study:
  name: tissue_characterization
  base: ../sessions/tissue_force_protocol.yaml
  trials: 1
factors:
  stiffness:
    "0.7": {set: {sim.tissue.toe_stretch: 0.000714286, sim.tissue.toe_curvature: 5600.0}}
    "1.0": {}
    "1.4": {set: {sim.tissue.toe_stretch: 0.000357143, sim.tissue.toe_curvature: 11200.0}}
  adhesion:
    uniform: {}
    field: {set: {sim.tissue.adhesion_field.cv: 0.3, sim.tissue.adhesion_field.seed: 1}}
metrics:
  - toe_linear_force_n
  - toe_linear_strain
  - linear_failure_force_n
  - linear_failure_strain
  - linear_stiffness_n
  - tears
  - peeled_length_m
plots:
  - {kind: tissue_curve, metric: linear_stiffness_n, x: adhesion, facet: stiffness}
