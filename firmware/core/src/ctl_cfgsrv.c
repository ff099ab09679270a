/* The configuration served over a bus (satmd/ctl_cfgsrv.h). */
#include "satmd/ctl_cfgsrv.h"

#include <stdbool.h>

void ctl_cfgsrv_init(ctl_cfgsrv_t *s, const ctl_config_t *running, ctl_store_status_t boot)
{
    s->staged = *running;
    s->replaced = false;
    s->set = NULL;
    s->pending = false;
    s->boot = boot;
    s->last_load = boot;
    s->bad = NULL;
    s->requests = 0u;
    s->refused = 0u;
    s->saves = 0u;
    s->loads = 0u;
    s->reinits = 0u;
    s->whole = false;
    ctl_auth_init(&s->auth, 0u);
    s->old = 0.0f;
    s->defaults = NULL;
}

void ctl_cfgsrv_set_defaults(ctl_cfgsrv_t *s, const ctl_config_t *defaults)
{
    s->defaults = defaults;
}

void ctl_cfgsrv_allow_writes(ctl_cfgsrv_t *s, uint32_t writer)
{
    ctl_auth_set_writer(&s->auth, writer);
}

float ctl_cfgsrv_in_force(const ctl_t *ctl, const ctl_param_desc_t *d)
{
    return ctl_params_value(&ctl->cfg, &ctl->pending, d);
}

uint32_t ctl_cfgsrv_next_change(const ctl_cfgsrv_t *s, const ctl_t *ctl, uint32_t from,
                                float *old, float *now)
{
    /* after a REINIT the running configuration, else the value in force */
    ctl_param_entry_t e = {from, NULL, 0.0f};
    bool changed = false;
    while (!changed && ctl_params_visit(&ctl->cfg, s->replaced ? NULL : &ctl->pending, &e)) {
        *old = s->replaced ? ctl_param_get(&s->staged, e.d) : s->old;
        *now = e.value;
        changed = (s->replaced || (e.d == s->set)) && (*old != *now);
        e.index += changed ? 0u : 1u;
    }
    return e.index;
}

/* the entry's value in force: the staged one while a staged change waits */
static float entry_value(const ctl_cfgsrv_t *s, const ctl_t *ctl, const ctl_param_desc_t *d)
{
    return (!d->online && s->pending) ? ctl_param_get(&s->staged, d) : ctl_cfgsrv_in_force(ctl, d);
}

/* An online entry goes to the controller, any other is staged; both into the
 * staged configuration (a REINIT after LOAD or DEFAULTS applies it whole, the
 * other REINITs take the online entries in force). */
static ctl_cfg_result_t do_set(ctl_cfgsrv_t *s, ctl_t *ctl, const ctl_param_desc_t *d, float value)
{
    ctl_cfg_result_t r = CTL_CFG_OK;
    if (d->online) {
        r = (ctl_set_param(ctl, d->online_id, value) == CTL_OK) ? CTL_CFG_OK : CTL_CFG_RANGE;
    } else if (ctl_param_check(d, value, s->staged.rate_hz) != CTL_OK) {
        r = CTL_CFG_RANGE;
    } else {
        s->pending = true;
        r = CTL_CFG_PENDING;
    }
    if (r != CTL_CFG_RANGE) {
        ctl_param_put(&s->staged, d, value);
        s->set = d->online ? d : NULL;
    } else {
        s->bad = d;
    }
    return r;
}

/* the online entries in force into the staged configuration */
static void follow_online(ctl_cfgsrv_t *s, const ctl_t *ctl)
{
    ctl_param_entry_t e = {0u, NULL, 0.0f};
    while (ctl_params_visit(&ctl->cfg, &ctl->pending, &e)) {
        if (e.d->online) {
            ctl_param_put(&s->staged, e.d, e.value);
        }
        e.index++;
    }
}

/* a and b exchanged in place (no third configuration on the stack) */
static void swap_config(ctl_config_t *a, ctl_config_t *b)
{
    unsigned char *pa = (unsigned char *)a;
    unsigned char *pb = (unsigned char *)b;
    for (size_t i = 0u; i < sizeof *a; ++i) {
        const unsigned char t = pa[i];
        pa[i] = pb[i];
        pb[i] = t;
    }
}

static ctl_cfg_result_t do_reinit(ctl_cfgsrv_t *s, ctl_t *ctl)
{
    const ctl_param_desc_t *bad = NULL;
    if (!s->whole) {
        follow_online(s, ctl); /* changed by the parameter queue since they were staged */
    }
    if (ctl_params_check_config(&s->staged, &bad) != CTL_OK) {
        s->bad = bad;
        return CTL_CFG_RANGE;
    }
    if (ctl_config_check(&s->staged, NULL) != CTL_OK) {
        return CTL_CFG_INIT; /* the controller keeps running as it was */
    }
    /* the controller takes staged, staged keeps the configuration in force it
     * replaced: what changed, for ctl_cfgsrv_next_change */
    ctl_params_apply(&ctl->cfg, &ctl->pending);
    swap_config(&ctl->cfg, &s->staged);
    s->replaced = true;
    if (ctl_init(ctl, &ctl->cfg) != CTL_OK) {
        return CTL_CFG_INIT;
    }
    s->pending = false;
    s->whole = false;
    s->reinits++;
    const float hold_steps = CTL_CFG_REINIT_HOLD_S * ctl->cfg.rate_hz;
    ctl_hold_failsafe(ctl, (uint32_t)hold_steps + 1u);
    return CTL_CFG_OK;
}

static ctl_cfg_result_t do_load(ctl_cfgsrv_t *s, const uint8_t *store, size_t store_len)
{
    const ctl_param_desc_t *bad = NULL;
    /* decoded straight into the staged configuration: a refused block leaves it as it was */
    s->last_load = ctl_store_decode(store, store_len, &s->staged, &bad);
    s->loads++;
    if (s->last_load != CTL_STORE_OK) {
        s->bad = bad;
        return CTL_CFG_STORE;
    }
    s->pending = true;
    s->whole = true;
    return CTL_CFG_PENDING;
}

static ctl_cfg_result_t do_entry(ctl_cfgsrv_t *s, ctl_t *ctl, ctl_cfg_op_t op, uint32_t index,
                                 float value, float *value_out)
{
    if (index >= (uint32_t)ctl_params_count()) {
        return CTL_CFG_UNKNOWN;
    }
    const ctl_param_desc_t *d = &ctl_params_table()[index];
    ctl_cfg_result_t r = CTL_CFG_OK;
    if (op == CTL_CFG_SET) {
        s->old = entry_value(s, ctl, d);
        r = do_set(s, ctl, d, value);
    }
    if (value_out != NULL) {
        *value_out = entry_value(s, ctl, d);
    }
    return r;
}

/* CTL_CFG_OK when sender may run op, else why not (counted by the guard) */
static ctl_cfg_result_t authorise(ctl_cfgsrv_t *s, uint32_t sender, ctl_cfg_op_t op)
{
    ctl_cfg_result_t r = CTL_CFG_OK;
    if (op != CTL_CFG_GET) {
        const ctl_auth_result_t a = ctl_auth_write(&s->auth, sender);
        if (a == CTL_AUTH_DISABLED) {
            r = CTL_CFG_DENIED;
        } else if (a == CTL_AUTH_SENDER) {
            r = CTL_CFG_SENDER;
        } else {
            r = CTL_CFG_OK; /* the authorised writer */
        }
    }
    return r;
}

/* an authorised request */
static ctl_cfg_result_t serve(ctl_cfgsrv_t *s, ctl_t *ctl, ctl_cfg_op_t op, uint32_t index,
                              float value, float *value_out, uint8_t *store, size_t store_len)
{
    ctl_cfg_result_t r = CTL_CFG_BAD_OP;
    switch (op) {
    case CTL_CFG_GET:
    case CTL_CFG_SET:
        r = do_entry(s, ctl, op, index, value, value_out);
        break;
    case CTL_CFG_SAVE:
        r = (ctl_store_encode(&ctl->cfg, &ctl->pending, store, store_len) > 0u) ? CTL_CFG_WRITE
                                                                                  : CTL_CFG_STORE;
        s->saves += (r == CTL_CFG_WRITE) ? 1u : 0u;
        break;
    case CTL_CFG_LOAD:
        r = do_load(s, store, store_len);
        break;
    case CTL_CFG_DEFAULTS:
        if (s->defaults != NULL) {
            s->staged = *s->defaults;
        } else {
            ctl_config_default(&s->staged);
        }
        s->pending = true;
        s->whole = true;
        r = CTL_CFG_PENDING;
        break;
    case CTL_CFG_REINIT:
        r = do_reinit(s, ctl);
        break;
    case CTL_CFG_REARM:
        r = ctl_rearm(ctl) ? CTL_CFG_OK : CTL_CFG_RANGE;
        break;
    default:
        r = CTL_CFG_BAD_OP;
        break;
    }
    return r;
}

ctl_cfg_result_t ctl_cfgsrv_handle(ctl_cfgsrv_t *s, ctl_t *ctl, uint32_t sender,
                                   ctl_cfg_op_t op, uint32_t index, float value,
                                   float *value_out, uint8_t *store, size_t store_len)
{
    s->requests++;
    s->bad = NULL;
    s->set = NULL;
    if (s->replaced) {
        s->staged = ctl->cfg; /* staged follows the running configuration again */
        s->replaced = false;
    }
    ctl_cfg_result_t r = authorise(s, sender, op);
    if (r == CTL_CFG_OK) {
        r = serve(s, ctl, op, index, value, value_out, store, store_len);
    } else if ((value_out != NULL) && (index < (uint32_t)ctl_params_count())) {
        *value_out = entry_value(s, ctl, &ctl_params_table()[index]);
    } else {
        /* refused, nothing to read back */
    }
    if ((r != CTL_CFG_OK) && (r != CTL_CFG_PENDING) && (r != CTL_CFG_WRITE)) {
        s->refused++;
    }
    return r;
}

ctl_cfg_result_t ctl_cfgsrv_write_failed(ctl_cfgsrv_t *s)
{
    s->saves--;
    s->refused++;
    return CTL_CFG_STORE;
}

const char *ctl_cfg_result_name(ctl_cfg_result_t r)
{
    const char *name = "?";
    switch (r) {
    case CTL_CFG_OK: name = "ok"; break;
    case CTL_CFG_PENDING: name = "pending"; break;
    case CTL_CFG_WRITE: name = "write"; break;
    case CTL_CFG_UNKNOWN: name = "unknown"; break;
    case CTL_CFG_RANGE: name = "range"; break;
    case CTL_CFG_STORE: name = "store"; break;
    case CTL_CFG_BAD_OP: name = "bad-op"; break;
    case CTL_CFG_INIT: name = "init"; break;
    case CTL_CFG_DENIED: name = "denied"; break;
    case CTL_CFG_SENDER: name = "sender"; break;
    default: name = "?"; break;
    }
    return name;
}
