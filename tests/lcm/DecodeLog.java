// Decode every event of an LCM log by its type fingerprint with the generated
// Java classes (satmd-lcmtypes.jar) and lcm.jar, the way lcm-spy finds types,
// and print the last message of each type as one line "type field=value ...".
import java.io.DataInputStream;
import java.io.ByteArrayInputStream;
import java.lang.reflect.Field;
import java.lang.reflect.Modifier;
import java.util.HashMap;
import java.util.LinkedHashMap;
import java.util.Map;

import lcm.logging.Log;

public class DecodeLog {
    public static void main(String[] args) throws Exception {
        String[] names = {"sensor_frame", "damper_cmd", "ctrl_status", "ctrl_params", "rig_truth", "run_info",
                          "ctrl_param_change", "ctrl_config_ack"};
        Map<Long, Class<?>> byFingerprint = new HashMap<>();
        for (String n : names) {
            Class<?> c = Class.forName("satmd." + n);
            byFingerprint.put(c.getField("LCM_FINGERPRINT").getLong(null), c);
        }
        Map<String, String> first = new LinkedHashMap<>();
        Map<String, Integer> count = new LinkedHashMap<>();
        int unknown = 0;
        Log log = new Log(args[0], "r");
        while (true) {
            Log.Event ev;
            try {
                ev = log.readNext();
            } catch (java.io.EOFException e) {
                break;
            }
            if (ev.data.length < 8) { unknown++; continue; }
            long fp = new DataInputStream(new ByteArrayInputStream(ev.data)).readLong();
            Class<?> c = byFingerprint.get(fp);
            if (c == null) { unknown++; continue; }
            Object msg = c.getConstructor(byte[].class).newInstance((Object) ev.data);
            String n = c.getSimpleName();
            count.merge(n, 1, Integer::sum);
            first.put(n, describe(msg) + " channel=" + ev.channel); // keep the last of each type
        }
        for (Map.Entry<String, String> e : first.entrySet())
            System.out.println(e.getKey() + " count=" + count.get(e.getKey()) + " " + e.getValue());
        System.out.println("unknown count=" + unknown);
    }

    static String describe(Object msg) throws IllegalAccessException {
        StringBuilder sb = new StringBuilder();
        for (Field f : msg.getClass().getFields()) {
            if (Modifier.isStatic(f.getModifiers())) continue;
            Object v = f.get(msg);
            String s;
            if (v instanceof double[]) {
                double[] a = (double[]) v;
                s = a.length > 0 ? Double.toString(a[0]) : "[]";  // first sample of a column
            } else {
                s = String.valueOf(v);
            }
            if (sb.length() > 0) sb.append(' ');
            sb.append(f.getName()).append('=').append(s.replace(' ', '_'));
        }
        return sb.toString();
    }
}
