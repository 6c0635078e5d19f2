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
  # tau = 2 sigma of the HMD's ~1 cm depth noise (95 % of the plane's points within the band).
  # Measured over 10 seeds (HMD scan, 8 contacts on the top, 20 iterations; docs/STUDY.md):
  # median IoU of the inliers with the top 0.37 / 0.66 / 0.82 / 0.88 / 0.89 / 0.88 at tau
  # 5 / 10 / 15 / 20 / 25 / 30 mm, while the share of corner-protector points taken in grows
  # 0.07 / 0.20 / 0.40 / 0.62 / 0.71 / 0.87. 20 mm is where the IoU levels off with the fewest
  # protector points (the participant crops those out in S2).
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
# Behaviour and response model of the simulated participants (docs/SIMULATION.md); unset =
# the defaults. The 1.6 m top does not fit the HMD's field of view from where the participant
# stands: cropping its rim and the protectors takes about a dozen rectangles, not 8
# (docs/SIMULATION.md, "The box study").
simulation:
  behaviour:
    max_edits: 12
