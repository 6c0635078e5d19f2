# The qualitative segmentation evaluation on the test object (paper, Fig. "test object"):
# several contact-point sets per region, each segmented with Algorithm 1; no participants,
# no questionnaires.
kind: segmentation_evaluation
title: Segmentation of the test object's regions
description: >-
  For each region of the test object (flat top, slope, sphere cap, free-form surface), several
  sets of contact points placed as a person would (few, some, many; 10 % just outside the
  region) are segmented; the result is compared with the region's ground truth.
workpiece: test_object
sensor: rgbd
task:
  tau: 0.005
  refit_rounds: 3
  tool: detail50
contact_sets:
  flat_top:
    - {name: few, k: 3, seed: 0}
    - {name: some, k: 6, seed: 1}
    - {name: many, k: 12, seed: 2}
  slope:
    - {name: few, k: 3, seed: 0}
    - {name: some, k: 6, seed: 1}
    - {name: many, k: 12, seed: 2}
  sphere_cap:
    - {name: few, k: 4, seed: 0}
    - {name: some, k: 8, seed: 1}
    - {name: many, k: 16, seed: 2}
  freeform:
    - {name: few, k: 6, seed: 0}
    - {name: some, k: 12, seed: 1}
    - {name: many, k: 24, seed: 2}
