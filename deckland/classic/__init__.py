"""The classic landing pipeline (thesis chapter 4): marker, EKF, damped spring, cameras."""
