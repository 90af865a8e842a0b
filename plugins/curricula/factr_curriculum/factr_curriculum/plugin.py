"""Entry-point module: registers the curriculum operators and schedulers with factr.

Registration is lazy ("module:Class" strings with their config classes), so `factr plugins` imports neither
torch nor the operator code; the classes load when a train job builds them.
"""

from factr_api.plugins import hookimpl
from factr_curriculum import config as c


@hookimpl
def factr_register_curriculum_operators(register):
    register("factr_curriculum.operators:BlurOperator", config_cls=c.BlurOperatorConfig)
    register("factr_curriculum.operators:DownsampleOperator", config_cls=c.DownsampleOperatorConfig)


@hookimpl
def factr_register_curriculum_schedulers(register):
    register("factr_curriculum.schedulers:ConstantScheduler", config_cls=c.ConstantSchedulerConfig)
    register("factr_curriculum.schedulers:LinearScheduler", config_cls=c.LinearSchedulerConfig)
    register("factr_curriculum.schedulers:CosineScheduler", config_cls=c.CosineSchedulerConfig)
    register("factr_curriculum.schedulers:ExponentialScheduler", config_cls=c.ExponentialSchedulerConfig)
    register("factr_curriculum.schedulers:StepScheduler", config_cls=c.StepSchedulerConfig)
    register("factr_curriculum.adaptive:AdaptiveScheduler", config_cls=c.AdaptiveSchedulerConfig)
