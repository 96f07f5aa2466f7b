"""The design procedure of ``hypersonic-cosim design``: from what is known of a plant of the paper's class (its
gain matrix B and drift f over the workspace, stated or sampled), the host's step and order, the constants of
a controller description (lambda, Phi, b, delta_mu, Delta, eps_mu, mu_initial, the network grid) with the
reasons, and the description's own constants checked against the theorem's conditions and the sampled-loop
rule (docs/derivation.md, section 14)."""
