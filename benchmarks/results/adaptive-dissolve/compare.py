"""Per-family mean gap of sweep runs: ``compare.py [-v] LABEL=FILE[:CONFIG_JSON] ...``.

Each FILE holds the JSON lines of ``../restart-interval/run_params.py``; CONFIG_JSON picks
the runs of one ``TabuParams`` override. Only instances in every column are compared;
``-v`` also prints each instance (gap/routes)."""
import json,sys,collections
args=[a for a in sys.argv[1:] if a!='-v']; verbose='-v' in sys.argv
cols=[]
for a in args:
    lab,rest=a.split('=',1)
    if ':' in rest: f,c=rest.split(':',1); c=json.dumps(json.loads(c),sort_keys=True)
    else: f,c=rest,None
    d={}
    for l in open(f):
        r=json.loads(l)
        if c is None or json.dumps(r['cfg'],sort_keys=True)==c: d[r['inst']]=r
    cols.append((lab,d))
common=set.intersection(*[set(d) for _,d in cols])
def family(i):
    if '_' in i: return i.split('_')[0]
    if i.startswith('RC'): return 'RC'+i[2]
    return i[0]+i[1]
F=collections.defaultdict(lambda: collections.defaultdict(list))
for i in sorted(common):
    if verbose: print(f"{i:10s}", ' '.join(f"{d[i]['gap']:6.2f}/{d[i]['routes']:<3d}" for _,d in cols))
    for lab,d in cols: F[family(i)][lab].append(d[i]['gap']); F['all'][lab].append(d[i]['gap'])
print(f"{'family':8s} n  "+' '.join(f"{lab:>9s}" for lab,_ in cols))
for f in sorted(F, key=lambda x:(x=='all',x)):
    n=len(F[f][cols[0][0]])
    print(f"{f:8s}{n:3d}  "+' '.join(f"{sum(F[f][lab])/n:9.3f}" for lab,_ in cols))
