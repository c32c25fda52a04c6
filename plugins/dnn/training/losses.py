"""The GLVL losses: triplet on global descriptors; SuperPoint keypoint CE and descriptor hinge."""

import torch
import torch.nn.functional as F

from contract import CELL


def holds_centre(meta_view, meta_patch):
    """len(views) x len(patches) bool: patch j's square window holds view i's centre (same map,
    |dx| and |dy| below half the side), glvl-bench's test of a correct patch (`Patch::Contains`).

    meta rows: (map id, centre x m, centre y m, patch side m). Such a patch is not a negative.
    """
    same = meta_view[:, None, 0] == meta_patch[None, :, 0]
    d = (meta_view[:, None, 1:3] - meta_patch[None, :, 1:3]).abs().amax(dim=2)
    return same & (d < 0.5 * meta_patch[None, :, 3])


def triplet_loss(g_patch, g_view, meta, meta_view, margin=0.2, g_nbr=None, meta_nbr=None):
    """Triplet loss with margin on L2-normalised global descriptors, hardest negative in batch.

    Anchor: a view (the query); positive: the patch it shows; negatives: every patch of the
    batch that does not hold the view's centre, and every neighbour patch (`g_nbr`: for each
    sample the patch 0.6-1.0 sides away, data.neighbour_patch) that does not: the hard negatives
    that decide recall@1 among the overlapping patches of an index. Symmetric term with the patch
    as anchor and the views whose centre it does not hold as negatives. Returns (loss, fraction
    of anchors whose positive is nearer than all negatives).
    """
    d = torch.cdist(g_view, g_patch)  # d[i, j] = |view_i - patch_j|
    pos = d.diagonal()
    big = torch.full_like(d, 10.0)
    invalid = holds_centre(meta_view, meta)
    neg_v = torch.where(invalid, big, d).min(dim=1).values  # view anchor, patch negatives
    neg_p = torch.where(invalid, big, d).min(dim=0).values  # patch anchor, view negatives
    if g_nbr is not None:
        dn = torch.cdist(g_view, g_nbr)
        neg_n = torch.where(holds_centre(meta_view, meta_nbr), torch.full_like(dn, 10.0), dn)
        neg_v = torch.minimum(neg_v, neg_n.min(dim=1).values)
    loss = 0.5 * (F.relu(pos - neg_v + margin).mean() + F.relu(pos - neg_p + margin).mean())
    return loss, (pos < neg_v).float().mean()


def cell_valid(valid):
    """B x H x W {0,1} pixel validity -> B x H/8 x W/8 bool: cells fully valid."""
    return F.max_pool2d(1.0 - valid.float().unsqueeze(1), CELL).squeeze(1) < 0.5


def keypoint_loss(semi, labels, valid_cells=None):
    """Cross-entropy over the 65 classes of each 8x8 cell (64 positions + dustbin)."""
    ce = F.cross_entropy(semi, labels.long(), reduction="none")
    if valid_cells is None:
        return ce.mean()
    v = valid_cells.float()
    return (ce * v).sum() / v.sum().clamp(min=1)


def cell_centres(h, w, device):
    ys, xs = torch.meshgrid(torch.arange(h, device=device), torch.arange(w, device=device),
                            indexing="ij")
    return torch.stack([xs, ys], -1).reshape(-1, 2).float() * CELL + (CELL - 1) / 2.0


def warp_points(H, pts):
    """H: B x 3 x 3, pts: N x 2 -> B x N x 2."""
    ph = torch.cat([pts, torch.ones_like(pts[:, :1])], 1)  # N x 3
    q = torch.einsum("bij,nj->bni", H, ph)
    return q[..., :2] / q[..., 2:].clamp(min=1e-8)


def descriptor_loss(desc_p, desc_v, H_view_from_patch, view_valid_cells, pos_margin=1.0,
                    neg_margin=0.2, pos_radius=CELL - 0.5):
    """SuperPoint's descriptor hinge loss over all cell pairs of a pair of images.

    Cell (i, j) of the patch and cell (k, l) of the view correspond when the patch cell centre
    warped by the known homography lies within `pos_radius` px of the view cell centre.
    Loss = mean over corresponding pairs of max(0, 1 - d.d') + mean over the others of
    max(0, d.d' - 0.2); averaging the two sets separately plays the role of SuperPoint's
    lambda_d = 250 (positives are ~1 in 500 pairs). View cells off the valid view are ignored.
    Descriptor (i, j) belongs to the cell centre (8 j + 3.5, 8 i + 3.5), as sampled in C++.
    """
    b, d, h, w = desc_p.shape
    dp = F.normalize(desc_p.flatten(2), dim=1)  # B x D x N
    dv = F.normalize(desc_v.flatten(2), dim=1)
    dot = torch.einsum("bdn,bdm->bnm", dp, dv)  # B x N(patch) x M(view)
    c = cell_centres(h, w, desc_p.device)
    wp = warp_points(H_view_from_patch, c)  # B x N x 2
    dist = torch.cdist(wp, c.unsqueeze(0).expand(b, -1, -1))  # B x N x M
    s = (dist <= pos_radius).float()
    vmask = view_valid_cells.flatten(1).float().unsqueeze(1)  # B x 1 x M
    pos = s * vmask
    neg = (1 - s) * vmask
    lp = (F.relu(pos_margin - dot) * pos).sum() / pos.sum().clamp(min=1)
    ln = (F.relu(dot - neg_margin) * neg).sum() / neg.sum().clamp(min=1)
    return lp + ln, lp, ln
