"""The geometry of one surface and of the curves on it: charts and level sets (one kernel), framed curves,
the Darboux frame and its invariants (eq. 1), and the small vector and SO(3) helpers they share."""
