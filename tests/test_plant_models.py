"""What a design asks of its plant (`PlantModel`), for every model.

A dual-spin spacecraft, the matrices themselves, matrices read from files
and an FE rotor each give the plant at their own spin rate or at another,
a copy with values changed, and their coordinates and units; `Design` goes
through these members only.
"""

import numpy as np
import pytest
import scipy.sparse
from conftest import PAPER_DESIGN, ROOT

import workbench as wb
from workbench.plant.fe_rotor import fe_rotor
from workbench.plant.gyroscopic import PlantModel
from workbench.plant.model_files import FilesModel


def _models(tmp_path):
    craft = wb.DualSpinSpacecraft.paper_1979()
    matrices = wb.GyroscopicSystem(np.eye(2), [[0.0, 1.0], [-1.0, 0.0]], 4.0 * np.eye(2))
    rotor = fe_rotor(elements=3)
    np.savez(tmp_path / "m.npz", m=rotor.m.toarray())
    np.savez(tmp_path / "g.npz", g=rotor.G.toarray())
    np.savez(tmp_path / "k.npz", k=rotor.k.toarray())
    files = FilesModel.from_files(
        tmp_path / "m.npz", tmp_path / "k.npz", g=tmp_path / "g.npz", spin_rate=100.0
    )
    return {
        "dual_spin": craft,
        "matrices": matrices,
        "files": files,
        "fe_rotor": rotor.replace(spin_rate=100.0),
    }


def test_every_model_is_a_plant_model_with_its_members(tmp_path):
    for name, model in _models(tmp_path).items():
        assert isinstance(model, PlantModel) and model.model == name
        system = model.system()
        assert isinstance(system, wb.GyroscopicSystem)
        assert system.coordinates == tuple(model.coordinates)
        assert system.n == len(model.coordinates)


def _dense(matrix):
    return matrix.toarray() if scipy.sparse.issparse(matrix) else np.asarray(matrix)


def test_another_spin_rate_scales_the_gyroscopic_matrix(tmp_path):
    for name, model in _models(tmp_path).items():
        if model.spin_rate is None:
            with pytest.raises(ValueError, match="no spin rate to vary"):
                model.system(2.0)
            continue
        nominal, faster = model.system(), model.system(2.0 * model.spin_rate)
        np.testing.assert_allclose(
            _dense(faster.g), 2.0 * _dense(nominal.g), rtol=1e-12, atol=0, err_msg=name
        )
        same = model.replace(spin_rate=model.spin_rate).system()
        np.testing.assert_array_equal(_dense(same.k), _dense(nominal.k))


def test_replace_refuses_unknown_values(tmp_path):
    for model in _models(tmp_path).values():
        with pytest.raises(TypeError, match="unknown"):
            model.replace(no_such_value=1.0)


def test_an_fe_rotor_needs_a_spin_rate():
    with pytest.raises(ValueError, match="per unit spin rate"):
        fe_rotor(elements=3).system()


def test_designs_hold_plant_models():
    for path in (PAPER_DESIGN, ROOT / "designs" / "rotor.toml"):
        design = wb.load_design(path)
        assert isinstance(design.plant, PlantModel)
        assert design.spin_rate == design.plant.spin_rate
