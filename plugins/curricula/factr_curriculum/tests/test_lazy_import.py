"""`factr plugins` must stay cheap: registering the curriculum never imports torch."""

import subprocess
import sys

CODE = """
import sys
from factr_api.plugins import make_plugin_manager
from factr_curriculum import plugin, config, scale
reg = make_plugin_manager(plugins=[plugin], autoload=False).registry
names = sorted(r.type_name for r in reg.all())
assert names == ['adaptive', 'blur', 'constant', 'cosine', 'downsample', 'exponential', 'linear', 'step'], names
# the pure schedulers build and run without torch too
from factr_curriculum.schedulers import LinearScheduler
assert LinearScheduler(config.LinearSchedulerConfig(sigma0=2.0), total_steps=10).sigma(5) == 1.0
assert 'torch' not in sys.modules, 'torch was imported'
print('ok')
"""


def test_registration_and_schedulers_do_not_import_torch():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_lazy_targets_resolve_to_the_interfaces():
    from factr_api.interfaces import CurriculumOperator, CurriculumScheduler
    from factr_api.plugins import make_plugin_manager
    from factr_curriculum import plugin

    reg = make_plugin_manager(plugins=[plugin], autoload=False).registry
    for r in reg.all():
        base = CurriculumOperator if r.kind == "curriculum_operator" else CurriculumScheduler
        assert issubclass(r.cls, base) and r.cls.Config is r.config_cls and r.cls.type_name == r.type_name
