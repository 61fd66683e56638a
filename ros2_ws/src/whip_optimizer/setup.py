from glob import glob

from setuptools import find_packages, setup

package_name = 'whip_optimizer'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description='DIRECT-L search of whip-strike movements (L* objective), episode runners, the whip command and the optimiser node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'optimiser_node = whip_optimizer.optimiser_node:main',
            'recorder = whip_optimizer.recorder_node:main',
            'whip = whip_optimizer.cli:main',
        ],
    },
)
