# The paper's second user study (Sec. "Chair Sanding"): sand the curved seat area of the chair;
# five interfaces including the tablet + projector designs R-T and T-T; an RGB-D camera.
kind: study
title: Chair sanding (user study 2)
description: >-
  Program the robot to sand the chair's seat area (curved along both principal directions)
  with five interface designs; after each, model understanding, NASA-TLX, QUESI and UEQ.
workpiece: chair
target: seat_area
sensor: rgbd
task:
  tau: 0.005
conditions: [R-X, R-H, H-H, R-T, T-T]
counterbalancing:
  design: williams
  seed: 0
steps: [intro, contacts, edit, plan_validate, deploy]
questionnaires:
  after_each: [understanding, tlx, quesi, ueq]
hypotheses:
  - id: H1
    text: T-T causes the least workload during programming (NASA-TLX overall lowest)
    measure: tlx_overall
    condition: T-T
    claim: lowest
  - id: H2
    text: T-T increases the users' model understanding compared to R-X
    measure: understanding_overall
    condition: T-T
    claim: higher_than
    vs: [R-X]
  - id: H2b
    text: T-T does so without increasing the cognitive load (mental demand not above R-X; direction only)
    measure: tlx_mental
    condition: T-T
    claim: lower_than
    vs: [R-X]
    significant: false
  - id: H3
    text: T-T is the most user friendly (QUESI overall highest)
    measure: quesi_overall
    condition: T-T
    claim: highest
  - id: H4
    text: T-T is most effective to fulfil the task goal (UEQ efficiency highest)
    measure: ueq_efficiency
    condition: T-T
    claim: highest
  - id: H4b
    text: T-T is most effective to fulfil the task goal (QUESI goal achievement highest)
    measure: quesi_G
    condition: T-T
    claim: highest
analysis:
  alpha: 0.05
  hf_threshold: 0.75
  padjust: bonf
participants: 20
simulation: {}
