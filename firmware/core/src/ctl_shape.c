/* satmd firmware core: command shaping. See satmd/ctl_shape.h. */
#include <stdbool.h>

#include "satmd/ctl_law.h"
#include "satmd/ctl_shape.h"
#include "satmd/ctl_types.h"

void ctl_shape_configure(ctl_shape_config_t *c, const ctl_config_t *cfg)
{
    c->cmd_on_V = cfg->cmd_on_V;
    c->cmd_off_V = cfg->cmd_off_V;
    c->cmd_passive_V = cfg->cmd_passive_V;
    c->cmd_failsafe_V = cfg->cmd_failsafe_V;
}

void ctl_shape_reset(ctl_shape_state_t *s)
{
    s->on = false;
}
