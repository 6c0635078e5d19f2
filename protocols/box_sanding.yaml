# The paper's first user study (Sec. "Box Sanding"): sand the box's top plane without touching
# the corner protectors; five interfaces, the point cloud captured with a HoloLens 2.
kind: study
title: Box sanding (user study 1)
description: >-
  Program the robot to sand the horizontal top plane of the 160 x 45 x 45 cm box while
  avoiding the corner protectors, with five interface designs (paper, Table I).
workpiece: box
target: top
# The HoloLens 2 depth cloud: sparse, about 1 cm noise (workpieces.SENSORS["hmd"]).
sensor: hmd
task:
  # tau = 2 sigma of the HMD's ~1 cm depth noise: 95 % of the top plane's points lie within
  # the band (Gaussian noise along the normal), so the inliers cover the plane; the rgbd
  # default of 5 mm would keep only 38 % of them and leave holes. A wider band (3 sigma,
  # 99.7 %) would gain little and take in more of what stands up from the plane.
  tau: 0.02
conditions: [R-H/D, R-H/M, R-X, R-H, H-H]
counterbalancing:
  # The paper permuted the order "using a Latin square design"; the Williams design is the
  # Latin square that also balances first-order carry-over (10 sequences for 5 conditions).
  design: williams
  seed: 0
steps: [intro, contacts, edit, plan_validate, deploy]
questionnaires:
  after_each: [understanding, tlx, quesi]
hypotheses:
  - id: H1.1
    text: Visual feedback via an HMD reduces the workload during programming
    measure: tlx_overall
    condition: R-H
    claim: lower_than
    vs: [R-X]
  - id: H1.2
    text: Visual feedback via an HMD increases the users' model understanding
    measure: understanding_overall
    condition: R-H
    claim: higher_than
    vs: [R-X]
  - id: H2.1
    text: Selecting contact points by hand (in the HMD) reduces the workload
    measure: tlx_overall
    condition: H-H
    claim: lowest
  - id: H2.2
    text: Selecting contact points by hand increases usability and user satisfaction
    measure: quesi_overall
    condition: H-H
    claim: highest
  - id: H3
    text: Continuous feedback increases the users' model understanding compared to discrete feedback
    measure: understanding_overall
    condition: R-H
    claim: higher_than
    vs: [R-H/D]
analysis:
  alpha: 0.05
  hf_threshold: 0.75
  padjust: bonf
participants: 20
# Behaviour and response model of the simulated participants (docs/SIMULATION.md); empty =
# the defaults.
simulation: {}
