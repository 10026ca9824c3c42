"""The contract's lighting formulas (CONTRACT.md, "Lighting") written out in numpy, independently
of ggl_cli: the reference the analytic and transparency tests compare renders with."""

from __future__ import annotations

import math

import numpy as np


def light_geometry(P: np.ndarray, lt: dict):
    """(C = colour * intensity, unit L to the light, attenuation, spot cone factor) of one
    directional, point or spot light (a scene dict, the contract's defaults) at points P (..., 3)."""
    C = np.array(lt.get("color", [1, 1, 1])) * lt.get("intensity", 1.0)
    if lt["type"] == "directional":
        d = np.array(lt["direction"], float)
        L = np.broadcast_to(-d / np.linalg.norm(d), P.shape)
        att = np.ones(P.shape[:-1])
    else:
        to_light = np.array(lt["position"], float) - P
        dist = np.linalg.norm(to_light, axis=-1)
        L = to_light / dist[..., None]
        a = {"constant": 1.0, "linear": 0.0, "quadratic": 0.0, **lt.get("attenuation", {})}
        att = 1.0 / (a["constant"] + a["linear"] * dist + a["quadratic"] * dist ** 2)
    spot = np.ones(P.shape[:-1])
    if lt["type"] == "spot":
        d = np.array(lt["direction"], float)
        d /= np.linalg.norm(d)
        cos_theta = (-L * d).sum(-1)
        co = math.cos(math.radians(lt.get("outer_cone", 45)) / 2)
        ci = math.cos(math.radians(lt.get("inner_cone", 30)) / 2)
        t = np.clip((cos_theta - co) / (ci - co), 0, 1)
        spot = t ** lt.get("exponent", 1.0)
    return C, L, att, spot


def contract_lighting(P: np.ndarray, N: np.ndarray, eye, lights, mat, specular_model: str = "blinn") -> np.ndarray:
    """The contract's lighting sum plus emissive, linear and unclamped, at points P (..., 3)
    with unit normal N, seen from ``eye``; ``lights`` and ``mat`` as written in a scene."""
    eye = np.asarray(eye, np.float64)
    V = eye - P
    V /= np.linalg.norm(V, axis=-1, keepdims=True)
    Md = np.array(mat.get("diffuse", [0.8, 0.8, 0.8]))
    Ma = np.array(mat.get("ambient", Md))
    Ms = np.array(mat.get("specular", [0, 0, 0]))
    shin = mat.get("shininess", 32)
    total = np.zeros(P.shape)
    for lt in lights:
        if lt["type"] == "ambient":
            total += np.array(lt.get("color", [1, 1, 1])) * lt.get("intensity", 1.0) * Ma
            continue
        A = np.array(lt.get("ambient", [0, 0, 0]))
        C, L, att, spot = light_geometry(P, lt)
        ndl = L @ N
        diff = C * Md * np.maximum(ndl, 0)[..., None]
        if specular_model == "blinn":
            Hv = L + V
            Hv /= np.linalg.norm(Hv, axis=-1, keepdims=True)
            s = np.maximum(Hv @ N, 0) ** shin
        else:
            R = 2 * ndl[..., None] * N - L        # reflect(-L, N)
            s = np.maximum((R * V).sum(-1), 0) ** shin
        spec = C * Ms * np.where(ndl > 0, s, 0)[..., None]
        total += (A * Ma + spot[..., None] * (diff + spec)) * att[..., None]
    return total + np.array(mat.get("emissive", [0, 0, 0]))
