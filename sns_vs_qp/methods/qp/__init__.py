"""QP hierarchies on real QP backends: the slack-based cascade (``qp-cascade``), the
hierarchical least squares (``qp-lexls``) and DAQP's own hierarchy (``daqp-hier``)."""
