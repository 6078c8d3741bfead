//! Grasp quality beyond the paper (design §2.9).
