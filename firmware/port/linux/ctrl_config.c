/* satmd-ctrl: ctl_config_t <-> text over satmd/param_text.h. See ctrl_config.h. */
#include "ctrl_config.h"

#include "satmd/ctl_params.h"
#include "satmd/param_text.h"

int ctrl_config_set(ctl_config_t *cfg, const char *kv, char *err, size_t err_len)
{
    char why[400];
    if (satmd_param_set(cfg, kv, why, sizeof why) != 0) {
        snprintf(err, err_len, "--set %s", why);
        return -1;
    }
    return 0;
}

void ctrl_config_print(FILE *f, const ctl_config_t *cfg) { satmd_param_print(f, cfg); }

void ctrl_config_print_json(FILE *f, const ctl_config_t *cfg) { satmd_param_print_json(f, cfg); }

int ctrl_config_describe(const ctl_config_t *cfg, const char *field, char *buf, size_t len)
{
    return satmd_param_describe(cfg, field, buf, len);
}

const char *ctrl_law_name(int law)
{
    return law < 0 ? "?" : satmd_param_enum_name(ctl_param_find("law"), (uint32_t)law);
}

int ctrl_law_parse(const char *text)
{
    return satmd_param_enum_index(ctl_param_find("law"), text);
}
