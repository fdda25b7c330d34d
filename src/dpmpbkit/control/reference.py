"""The paper-style balance controller: the same algorithm as
:class:`~dpmpbkit.control.GradientBalanceController`, written as the paper would (eager
PyTorch autograd through ``model.rollout``, one candidate at a time). Kept to test and
to time the fast controller against."""

from __future__ import annotations

from .gradient import GradientBalanceController


class ReferenceGradientController(GradientBalanceController):
    """The same algorithm written as the paper would: eager PyTorch autograd through
    ``model.rollout``, batch 1, each learning-rate candidate evaluated on its own.

    Kept to check the fast controller against and to time it in the benchmark.
    """

    def _setup_model(self) -> None:
        import torch

        self.torch = torch
        self.dtype = self.model.s_mean.dtype
        self.pb_t = torch.as_tensor(self.pb, dtype=self.dtype)[None]

    def _initial_hidden(self):
        return tuple(h.to(self.dtype) for h in self.model.initial_hidden(1))

    def _rollout_n(self, s_n, u_n):
        """Predictions in normalised units (1, N, N_s) for u_n (N,) tensors."""
        m, torch = self.model, self.torch
        s = m.denormalise_s(torch.as_tensor(s_n, dtype=self.dtype))[None]
        u = (u_n * self.u_std + self.u_mean)[None, :, None]
        pred, _ = m.rollout(s, u, self.pb_t, self.hidden)
        return m.normalise_s(pred)

    def _step(self, s_n, u_n):
        torch, m = self.torch, self.model
        with torch.no_grad():
            s = m.denormalise_s(torch.as_tensor(s_n, dtype=self.dtype))[None]
            u = torch.tensor([[u_n * self.u_std + self.u_mean]], dtype=self.dtype)
            pred, hidden = m.step(s, u, self.pb_t, self.hidden)
        return m.normalise_s(pred)[0].double().numpy(), hidden

    def gradient(self, s_n, u_n):
        torch = self.torch
        u = torch.tensor(u_n, dtype=self.dtype, requires_grad=True)
        loss = self.loss(self._rollout_n(s_n, u), u[None])[0]
        (grad,) = torch.autograd.grad(loss, u)
        return grad.double().numpy(), float(loss.detach())

    def optimise(self, s_n, u_n):
        torch = self.torch
        init_loss = None
        for _ in range(self.params.n_epoch):
            grad, loss0 = self.gradient(s_n, u_n)
            if init_loss is None:
                init_loss = loss0
            best, best_loss = None, None
            for gamma in self.gammas:
                cand = u_n - gamma * grad
                with torch.no_grad():
                    c_t = torch.tensor(cand, dtype=self.dtype)
                    loss = float(self.loss(self._rollout_n(s_n, c_t), c_t[None])[0])
                if best_loss is None or loss < best_loss:
                    best, best_loss = cand, loss
            u_n = best
        return u_n, best_loss, init_loss
