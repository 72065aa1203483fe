"""D4: every numeric config and profile key has a sane range; an absurd value is refused
naming the file and key (it used to hang, overflow to NaN torque, or be silently used)."""
from __future__ import annotations

import re

import pytest

from bcfe_tools.config import load_config, load_profile
from bcfe_tools.errors import ConfigError, ProfileError
from bcfe_tools.paths import plant_profile_file

CONFIG = plant_profile_file("indy7_default").parents[1] / "configs" / "indy7_default.toml"


@pytest.mark.parametrize("pattern, value, key", [
    (r"\ndt = 0.00025 ", "\ndt = 1e-9 ", "dt"),  # never finished
    (r"\ndt = 0.00025 ", "\ndt = 0.1 ", "dt"),  # MuJoCo NaN (D6)
    (r"\nsubsteps = 1 ", "\nsubsteps = 1000000000 ", "substeps"),
    (r"\ninitial = 25.0", "\ninitial = 1e300", "thermal.initial"),  # NaN torque traceback
    (r"\ncopper_loss = 0.004", "\ncopper_loss = 1e300", "joints.joint0.copper_loss"),
    (r"\ntemp_coeff_coulomb = 0.003", "\ntemp_coeff_coulomb = 1e300", "joints.joint0.temp_coeff_coulomb"),
    (r"\nthermal_time_constant = 1200.0", "\nthermal_time_constant = 1e-300", "joints.joint0.thermal_time_constant"),
    (r"\nvs = 0.02", "\nvs = 1e-300", "joints.joint0.vs"),
    (r"\nsigma0 = 50000", "\nsigma0 = 1e300", "joints.joint0.sigma0"),
    (r"\nload_coeff = 0.02", "\nload_coeff = 1e300", "joints.joint0.load_coeff"),
    (r"\nvelocity_filter_hz = 200.0", "\nvelocity_filter_hz = 1e300", "sensors.velocity_filter_hz"),
    (r"\ntorque_noise = 0.003", "\ntorque_noise = 1e300", "sensors.torque_noise"),
    (r"\nencoder_counts = 65536", "\nencoder_counts = 1000000000000000000000", "sensors.encoder_counts"),
    (r"\ntimeconst = 0.01 ", "\ntimeconst = 1e300 ", "plate.timeconst"),
    (r"\nsolimp = \[0.9, 0.95, 0.001\]", "\nsolimp = [0.9, 5.0, 0.001]", "plate.solimp[1]"),
    (r"\nfriction = 0.4 ", "\nfriction = 1e300 ", "plate.friction"),
])
def test_absurd_profile_value_is_refused(tmp_path, pattern, value, key):
    """An absurd plant-profile value raises ProfileError naming the file and the key."""
    text = plant_profile_file("indy7_default").read_text()
    assert re.search(pattern, text), pattern
    bad = tmp_path / "bad.toml"
    bad.write_text(re.sub(pattern, value.replace("\\", "\\\\"), text, count=1))
    with pytest.raises(ProfileError, match=re.escape(str(bad)) + f".*key '{re.escape(key)}'.*range"):
        load_profile(bad)


@pytest.mark.parametrize("pattern, value, key", [
    (r"\ncontrol_rate_hz = 4000.0", "\ncontrol_rate_hz = 1e12", "control_rate_hz"),  # memory error before
    (r"\nK = \[550.0,", "\nK = [1e300,", "nric.K[0]"),
    (r"\ntorque = \[431.97,", "\ntorque = [1e300,", "limits.torque[0]"),
    (r"\nK_d = \[400.0,", "\nK_d = [1e300,", "nominal.task_space.K_d[0]"),
    (r"\nvalue = \[15.0\]", "\nvalue = [1e300]", "bound.joint0.value[0]"),
])
def test_absurd_config_value_is_refused(tmp_path, pattern, value, key):
    """An absurd bcfe.toml value raises ConfigError naming the file and the key."""
    text = CONFIG.read_text()
    assert re.search(pattern, text), pattern
    bad = tmp_path / "bcfe.toml"
    bad.write_text(re.sub(pattern, value, text, count=1))
    with pytest.raises(ConfigError, match=re.escape(str(bad)) + f".*key '{re.escape(key)}'"):
        load_config(bad)
