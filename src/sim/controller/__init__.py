"""The 1 kHz walking controller: references, estimator, stabiliser, whole-body IK."""
